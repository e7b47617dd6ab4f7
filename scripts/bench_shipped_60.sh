#!/usr/bin/env bash
# Rerun the cinecam-60 benchmarks that the README and docs/MODEL.md quote for the shipped
# model, after a new stage is shipped (nothing else should share the CPU). Every output goes
# under benchmarks/results/. The evaluator's reports are remade by
# `bash scripts/evaluate_shipped.sh cinecam-60` (FULL=1 for the keyframe protocols at 12,000).
#   STAGE_N=7 PREV=runs/cinecam-60-stage6.safetensors bash scripts/bench_shipped_60.sh
# STAGE_N is the shipped stage: its entry in guidance_interval.json is "cinecam-60 stage
# STAGE_N". PREV, when given, is the checkpoint of the stage it replaces, measured beside it in
# end_pose.json, velocity-60.json and orbit_views-60.json (velocity.json and orbit_views.json
# keep the stage-5 comparisons the docs quote; the *-stage6a.json copies keep stage 6a's). The
# held-out set is made first (seed 12345). The last five (seams, exposure bias, text at noise,
# attribute and quality against steps) take about 40 min of the script's time; the sampling
# timings (bench_sampling.py) depend on the network's shape, not its weights, and are not rerun.
set -euo pipefail
cd "$(dirname "$0")/.."
. .venv/bin/activate
export HF_HUB_OFFLINE=1
: "${STAGE_N:?set STAGE_N, the shipped stage of cinecam-60, e.g. 6}"
R=benchmarks/results
[ -f data/eval60/dataset.json ] || cinecam data generate --preset paper --out data/eval60 --seed 12345 --frames 60 --workers 2 --no-progress
set -x
python benchmarks/bench_end_pose.py --models ${PREV:+"$PREV"} cinecam-60 --data data/eval60 --n 600 \
  --k 32 --threads 2 | tee $R/end_pose.log
python benchmarks/bench_guidance_interval.py --model cinecam-60 --key "cinecam-60 stage $STAGE_N" \
  --data data/eval60 --n 800 --settings 2 2@0,0.95 2@0.1,0.9 2@0.2,0.9 --threads 2 \
  | tee "$R/guidance_interval-60-stage$STAGE_N.log"
python benchmarks/bench_movement_prompts.py --models cinecam-60 cinecam-300 --threads 2 | tee $R/movement_prompts.log
python benchmarks/bench_prompt_cuts.py --threads 2 | tee $R/prompt_cuts.log
python benchmarks/bench_prompt_cuts.py --models cinecam-60 --setting 1@0,1 --threads 2 \
  --out $R/prompt_cuts-60-w1.json | tee $R/prompt_cuts-60-w1.log
python benchmarks/bench_velocity.py --models ${PREV:+"$PREV"} cinecam-60 --data data/eval60 --n 600 \
  --out $R/velocity-60.json | tee $R/velocity-60.log
python benchmarks/bench_orbit_views.py --models ${PREV:+"$PREV"} cinecam-60 --data data/eval60 --threads 2 \
  --out $R/orbit_views-60.json | tee $R/orbit_views-60.log
python benchmarks/bench_seams.py --models cinecam-300 cinecam-60 --n 200 --threads 2 | tee $R/seams.log
python benchmarks/bench_exposure_bias.py --model cinecam-60 --n 200 | tee -a $R/exposure_bias.log
python benchmarks/bench_text_at_noise.py --models cinecam-60 --n 128 --threads 2 \
  --out $R/text_at_noise-60.json | tee $R/text_at_noise-60.log
python benchmarks/bench_attribute_steps.py --model cinecam-60 --n 2000 --steps 10 20 50 --threads 2 \
  | tee $R/attribute_steps.log
python benchmarks/bench_quality_steps.py --model cinecam-60 --steps 1000 50 20 10 --n 100 \
  --paired-n 500 --data data/eval60 --threads 2 | tee $R/quality_steps.log
