#!/usr/bin/env bash
# Evaluate a shipped model with the project's evaluator; reports (.md and .json) go to
# benchmarks/results/eval/. The held-out set (seed 12345, never used in training) is made first.
#   bash scripts/evaluate_shipped.sh [MODEL] [THREADS]      # default: cinecam-60, 2 threads
# Sizes: script-to-camera at the paper's 12,000; the keyframe protocols at KF_N (default 2,000)
# per replication, 2 replications (the paper's 12,000 takes about 6x longer on this CPU).
set -euo pipefail
cd "$(dirname "$0")/.."
. .venv/bin/activate
export HF_HUB_OFFLINE=1
M=${1:-cinecam-60}
T=${2:-2}
KF_N=${KF_N:-2000}
O=benchmarks/results/eval/$M
mkdir -p benchmarks/results/eval
[ -f data/eval60/dataset.json ] || cinecam data generate --preset paper --out data/eval60 --seed 12345 --frames 60 --workers 2 --no-progress
set -x
cinecam evaluate --checkpoint "$M" --protocol script_to_camera --replications 1 --data data/eval60 \
  --threads "$T" --out "$O-script.json" --out "$O-script.md"
E="cinecam evaluate --checkpoint $M --data data/eval60 --threads $T --size n_fid=$KF_N --size n_pairs_same_kf=$((KF_N / 5)) --size n_detail_shots=5 --size n_detail_samples=30"
$E --protocol near_style_keyframes,far_to_style_keyframes,same_keyframes_other_text,guidance_sweep,prompt_detail \
  --replications 2 --out "$O-keyframes.json" --out "$O-keyframes.md"
$E --protocol near_style_keyframes,far_to_style_keyframes --replications 1 --raw-keyframes \
  --out "$O-raw-keyframes.json" --out "$O-raw-keyframes.md"
$E --protocol near_style_keyframes,far_to_style_keyframes --replications 1 --keyframe-mode inpaint \
  --out "$O-inpaint.json" --out "$O-inpaint.md"
# the keyframe protocols at the paper's 12,000 samples (about 20 min on 2 threads of the Intel Xeon, 46 min on
# the AMD EPYC): FULL=1
if [ "${FULL:-}" = 1 ]; then
  cinecam evaluate --checkpoint "$M" --data data/eval60 --threads "$T" --size n_fid=12000 \
    --size n_pairs_same_kf=2000 --replications 2 \
    --protocol near_style_keyframes,far_to_style_keyframes,same_keyframes_other_text \
    --out "$O-keyframes-12000.json" --out "$O-keyframes-12000.md"
fi
