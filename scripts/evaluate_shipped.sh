#!/usr/bin/env bash
# Rewrite the committed evaluator reports of a shipped model (benchmarks/results/eval/, .md and
# .json); nothing else should share the CPU. The held-out set (seed 12345, never used in
# training) is made first: data/eval60 for cinecam-60, data/eval300 for cinecam-300.
#   bash scripts/evaluate_shipped.sh [MODEL] [THREADS]      # default: cinecam-60, 2 threads
# Sample sizes are the settings files in benchmarks/eval_settings/.
set -euo pipefail
cd "$(dirname "$0")/.."
. .venv/bin/activate
export HF_HUB_OFFLINE=1
M=${1:-cinecam-60}
T=${2:-2}
case "$M" in
  cinecam-60) F=60 ;;
  cinecam-300) F=300 ;;
  *) echo "evaluate_shipped.sh: MODEL is cinecam-60 or cinecam-300, got $M" >&2; exit 2 ;;
esac
D=data/eval$F
O=benchmarks/results/eval/$M
S=benchmarks/eval_settings
mkdir -p benchmarks/results/eval
[ -f $D/dataset.json ] || cinecam data generate --preset paper --grammar paper --out $D --seed 12345 --frames $F --workers 2 --no-progress
E="cinecam evaluate --model $M --data $D --threads $T"
set -x
if [ "$M" = cinecam-60 ]; then
  # script-to-camera at the paper's 12,000 samples; the paper's inpainting baseline
  $E script_to_camera --replications 1 --out "$O-script.json" --out "$O-script.md"
  $E near_style_keyframes far_to_style_keyframes --settings $S/inpaint.yaml --replications 1 \
    --out "$O-inpaint.json" --out "$O-inpaint.md"
else
  $E script_to_camera near_style_keyframes --settings $S/script-300.yaml --replications 1 \
    --out "$O-script.json" --out "$O-script.md"
fi
# the keyframe protocols: 2,000 samples x 2 replications, 400 keyframe pairs
$E near_style_keyframes far_to_style_keyframes same_keyframes_other_text \
  --settings $S/keyframes-2000.yaml --replications 2 --out "$O-keyframes.json" --out "$O-keyframes.md"
# the motion and prompt checks
$E keyframe_jerk seams velocity prompts --settings $S/checks.yaml --replications 1 \
  --out "$O-checks.json" --out "$O-checks.md"
if [ "$M" = cinecam-60 ]; then
  # the film moves, on a held-out film-grammar set (600 sequences, seed 12345)
  [ -f data/film60/dataset.json ] || cinecam data generate --sequences 600 --grammar film --seed 12345 --frames 60 --out data/film60 --no-progress
  cinecam evaluate --model $M --data data/film60 --threads 1 moves --settings $S/moves.yaml \
    --replications 1 --out "$O-moves.json" --out "$O-moves.md"
fi
# the film classifier (not a report; src/cinecam/assets/classifier/classifier-film.json says how
# it was made): cinecam evaluate --train-classifier --settings $S/classifier-film.yaml --seed 0 \
#   --threads 1 --out src/cinecam/assets/classifier/classifier-film.safetensors
