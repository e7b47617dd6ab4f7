#!/usr/bin/env bash
# Rerun the cinecam-300 benchmarks that the README and docs/MODEL.md quote for the shipped
# model, after a new stage is shipped (17 to 21 min on 2 cores of the Intel Xeon; nothing else
# should share the CPU). Every output goes under benchmarks/results/.
#   STAGE_N=19 PREV_N=18 bash scripts/bench_shipped_300.sh
# STAGE_N is the shipped stage: its entry in the files that keep one per stage
# (guidance_interval.json) is "cinecam-300 stage STAGE_N". PREV_N, when given, is the stage it
# replaces: runs/cinecam-300-stagePREV_N.safetensors (the copy STAGE=... of train_shipped.sh
# keeps) is re-measured under its own name where the entry "cinecam-300" is overwritten
# (exposure_bias.json). PUSH_OLDER lists the earlier stages' checkpoints that push_in_start.json
# compares; ORBIT_OLDER, when given, those of orbit_views-300.json and text_at_noise.json
# (which are rerun only then, and must repeat every row the docs quote); PUSH_OUT names
# push_in_start's output (default push_in_start: .json and .log under benchmarks/results), for
# a machine that lacks the earlier stages the file compares. The held-out set is made first
# (seed 12345).
set -euo pipefail
cd "$(dirname "$0")/.."
. .venv/bin/activate
export HF_HUB_OFFLINE=1
: "${STAGE_N:?set STAGE_N, the shipped stage of cinecam-300, e.g. 19}"
read -r -a PUSH <<< "${PUSH_OLDER:-}"
read -r -a ORB <<< "${ORBIT_OLDER:-}"
R=benchmarks/results
[ -f data/eval300/dataset.json ] || cinecam data generate --preset paper --out data/eval300 --seed 12345 --frames 300 --workers 2 --no-progress
set -x
cinecam evaluate --checkpoint cinecam-300 --protocol script_to_camera,near_style_keyframes \
  --data data/eval300 --size n_fid=2000 --size n_mm_prompts=10 --size n_mm_samples=50 \
  --replications 1 --threads 2 --out $R/eval/cinecam-300-script.json --out $R/eval/cinecam-300-script.md \
  2>&1 | tee $R/eval/cinecam-300-script.log
python benchmarks/bench_attribute_steps.py --model cinecam-300 --data data/eval300 --steps 20 --n 600 \
  --threads 2 --out $R/attribute_steps-300.json | tee $R/attribute_steps-300.log
python benchmarks/bench_attribute_steps.py --model cinecam-300 --data data/eval300 --steps 20 --n 2000 \
  --threads 2 --out $R/attribute_steps-300-2000.json | tee $R/attribute_steps-300-2000.log
python benchmarks/bench_scale_phrases.py --model cinecam-300 --data data/eval300 --n 1200 \
  --out $R/scale_phrases-300.json | tee $R/scale_phrases-300.log
python benchmarks/bench_pan_paths.py --model cinecam-300 --data data/eval300 --n 2000 \
  --out $R/pan_paths-300.json | tee $R/pan_paths-300.log
python benchmarks/bench_movement_prompts.py --models cinecam-60 cinecam-300 --threads 2 | tee $R/movement_prompts.log
python benchmarks/bench_prompt_cuts.py --threads 2 | tee $R/prompt_cuts.log
python benchmarks/bench_seams.py --models cinecam-300 cinecam-60 --n 200 --threads 2 | tee $R/seams.log
python benchmarks/bench_push_in_start.py --models cinecam-300 "${PUSH[@]}" \
  --out "$R/${PUSH_OUT:-push_in_start}.json" | tee "$R/${PUSH_OUT:-push_in_start}.log"
if [ -n "${PREV_N:-}" ]; then
  python benchmarks/bench_exposure_bias.py --model "runs/cinecam-300-stage$PREV_N.safetensors" \
    --key "cinecam-300 stage $PREV_N" \
    --data data/eval300 --n 100 --batch 100 | tee -a $R/exposure_bias-300.log
fi
python benchmarks/bench_exposure_bias.py --model cinecam-300 --data data/eval300 --n 100 --batch 100 \
  | tee -a $R/exposure_bias-300.log
python benchmarks/bench_guidance_interval.py --model cinecam-300 --key "cinecam-300 stage $STAGE_N" \
  --data data/eval300 --n 400 --settings 2@0,0.95 2@0,0.95+0.05,1 2@0.1,0.9+0.05,1 --threads 2 \
  | tee "$R/guidance_start-300-stage$STAGE_N.log"
if [ ${#ORB[@]} -gt 0 ]; then
  python benchmarks/bench_orbit_views.py --models "${ORB[@]}" cinecam-300 --data data/eval300 --threads 2 \
    --out $R/orbit_views-300.json | tee $R/orbit_views-300.log
  python benchmarks/bench_text_at_noise.py --models cinecam-60 "${ORB[@]}" cinecam-300 --n 128 --threads 2 \
    | tee $R/text_at_noise.log
fi
