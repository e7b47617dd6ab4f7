#!/usr/bin/env bash
# Train cinecam's shipped models on this machine's CPU (2 cores): data, then both models at once,
# one thread each, in the background; logs in runs/*.log. Resumable: rerun with RESUME=1.
# cinecam-60 has a second stage (STAGE=finetune), run once runs/cpu60 has finished, a third
# (STAGE=drift) from runs/cpu60-ft, a fourth (STAGE=hold) from runs/cpu60-drift, and a fifth
# (STAGE=orbit: orbits drawn 3x as often) from runs/cpu60-hold and a sixth (STAGE=clauses: a change
# "from A to B" cut into two condition tokens) from runs/cpu60-hold; cinecam-300 a second
# (STAGE=hold300) from runs/cpu300, a third (STAGE=long300) from runs/cpu300-hold and a fourth
# (STAGE=clauses300, the same text front end as STAGE=clauses) from runs/cpu300-long, a fifth
# (STAGE=more300, stage 4 continued) from the shipped stage-4 cinecam-300 and a sixth
# (STAGE=noise300: half the timesteps from the top 5% of the schedule) from the stage-5 one and
# a seventh (STAGE=settle300: a fifth of them, at a lower peak) from the stage-6 one and an eighth
# (STAGE=start300: the first frames weighted more, where a prompt names the start framing) from
# the stage-7 one.
set -euo pipefail
cd "$(dirname "$0")/.."
. .venv/bin/activate
export HF_HUB_OFFLINE=1
STEPS300=${STEPS300:-5000}
STEPS60=${STEPS60:-8000}
mkdir -p data runs
[ -f data/paper300/dataset.json ] || cinecam data generate --preset paper --out data/paper300 --seed 0 --frames 300 --workers 2 --no-progress
[ -f data/paper60/dataset.json ] || cinecam data generate --preset paper --out data/paper60 --seed 0 --frames 60 --workers 2 --no-progress
R=${RESUME:+--resume}
if [ "${STAGE:-}" = hold300 ]; then
  # stage 2 of cinecam-300: grow the hold channel and fine-tune stage 1's EMA weights with
  # keyframes in the guidance null condition and the difference strides of cinecam-60
  nohup cinecam train --config cpu --data data/paper300 --out runs/cpu300-hold \
    --init-from runs/cpu300/checkpoint.safetensors --hold-channel --steps "${STEPS300H:-10000}" \
    --lr 5e-4 --smooth-strides 1,4,16 --threads 2 --quiet $R > runs/cpu300-hold.log 2>&1 &
  echo "fine-tuning in the background: tail -f runs/cpu300-hold/loss.jsonl"
  exit 0
fi
if [ "${STAGE:-}" = long300 ]; then
  # stage 3 of cinecam-300: continue stage 2's EMA weights (a new warmup and linear decay from
  # a lower peak, another seed for the batches and noise); stage 2 ended with the loss still falling
  nohup cinecam train --config cpu --data data/paper300 --out runs/cpu300-long \
    --init-from runs/cpu300-hold/checkpoint.safetensors --hold-channel --steps "${STEPS300L:-20000}" \
    --lr 3e-4 --seed 3 --smooth-strides 1,4,16 --threads 2 --quiet $R > runs/cpu300-long.log 2>&1 &
  echo "fine-tuning in the background: tail -f runs/cpu300-long/loss.jsonl"
  exit 0
fi
if [ "${STAGE:-}" = clauses ]; then
  # stage 5 of cinecam-60: the text front end cuts each scale / view change into its start and
  # its end clause (--text-clauses transitions; docs/MODEL.md), fine-tuned from stage 4's EMA
  nohup cinecam train --config cpu60 --data data/paper60 --out runs/cpu60-clauses \
    --init-from runs/cpu60-hold/checkpoint.safetensors --hold-channel --text-clauses transitions \
    --steps "${STEPSC:-14000}" --lr 3e-4 --seed 4 --smooth-strides 1,4,16 --threads 2 --quiet $R \
    > runs/cpu60-clauses.log 2>&1 &
  echo "fine-tuning in the background: tail -f runs/cpu60-clauses/loss.jsonl"
  exit 0
fi
if [ "${STAGE:-}" = clauses300 ]; then
  # stage 4 of cinecam-300: STAGE=clauses's change of condition tokens, from stage 3's EMA
  nohup cinecam train --config cpu --data data/paper300 --out runs/cpu300-clauses \
    --init-from runs/cpu300-long/checkpoint.safetensors --hold-channel --text-clauses transitions \
    --steps "${STEPS300C:-6000}" --lr 3e-4 --seed 5 --smooth-strides 1,4,16 \
    --threads "${THREADS:-2}" --quiet $R > runs/cpu300-clauses.log 2>&1 &
  echo "fine-tuning in the background: tail -f runs/cpu300-clauses/loss.jsonl"
  exit 0
fi
if [ "${STAGE:-}" = more300 ]; then
  # stage 5 of cinecam-300: stage 4's recipe continued from the shipped weights (stage 4 ended
  # with the loss still falling); the shipped file is copied first, so that shipping the new
  # model cannot overwrite the weights it started from
  [ -f runs/cinecam-300-stage4.safetensors ] \
    || cp src/cinecam/assets/models/cinecam-300.safetensors runs/cinecam-300-stage4.safetensors
  nohup cinecam train --config cpu --data data/paper300 --out runs/cpu300-more \
    --init-from runs/cinecam-300-stage4.safetensors --hold-channel --text-clauses transitions \
    --steps "${STEPS300M:-6000}" --lr 3e-4 --seed 6 --smooth-strides 1,4,16 \
    --threads "${THREADS:-2}" --quiet $R > runs/cpu300-more.log 2>&1 &
  echo "fine-tuning in the background: tail -f runs/cpu300-more/loss.jsonl"
  exit 0
fi
if [ "${STAGE:-}" = noise300 ]; then
  # stage 6 of cinecam-300: at pure noise stage 5 ignored the text's orbit direction (an orbit's
  # turn is readable from x_t by t / T = 0.95 on 300 frames, so uniform timesteps taught it to
  # read x_t); half of each batch's timesteps now come from t / T in [0.95, 1). The shipped
  # stage-5 file is copied first, as in STAGE=more300
  [ -f runs/cinecam-300-stage5.safetensors ] \
    || cp src/cinecam/assets/models/cinecam-300.safetensors runs/cinecam-300-stage5.safetensors
  nohup cinecam train --config cpu --data data/paper300 --out runs/cpu300-noise \
    --init-from runs/cinecam-300-stage5.safetensors --hold-channel --text-clauses transitions \
    --steps "${STEPS300N:-3000}" --lr 3e-4 --seed 7 --smooth-strides 1,4,16 \
    --high-noise-share 0.5 --high-noise-from 0.95 --threads "${THREADS:-2}" --quiet $R \
    > runs/cpu300-noise.log 2>&1 &
  echo "fine-tuning in the background: tail -f runs/cpu300-noise/loss.jsonl"
  exit 0
fi
if [ "${STAGE:-}" = settle300 ]; then
  # stage 7 of cinecam-300: stage 6 read the direction from the words but lost start-view
  # precision; 2,000 steps more at peak lr 2e-4 with a fifth of the timesteps from the top 5%
  [ -f runs/cinecam-300-stage6.safetensors ] \
    || cp src/cinecam/assets/models/cinecam-300.safetensors runs/cinecam-300-stage6.safetensors
  nohup cinecam train --config cpu --data data/paper300 --out runs/cpu300-settle \
    --init-from runs/cinecam-300-stage6.safetensors --hold-channel --text-clauses transitions \
    --steps "${STEPS300S:-2000}" --lr 2e-4 --seed 8 --smooth-strides 1,4,16 \
    --high-noise-share 0.2 --high-noise-from 0.95 --threads "${THREADS:-2}" --quiet $R \
    > runs/cpu300-settle.log 2>&1 &
  echo "fine-tuning in the background: tail -f runs/cpu300-settle/loss.jsonl"
  exit 0
fi
if [ "${STAGE:-}" = start300 ]; then
  # stage 8 of cinecam-300: stage 7 started push-ins too far away (its start framing is one frame,
  # its end framing the whole held padding); 3,000 steps with the first 15 frames weighted more
  [ -f runs/cinecam-300-stage7.safetensors ] \
    || cp src/cinecam/assets/models/cinecam-300.safetensors runs/cinecam-300-stage7.safetensors
  nohup cinecam train --config cpu --data data/paper300 --out runs/cpu300-start \
    --init-from runs/cinecam-300-stage7.safetensors --hold-channel --text-clauses transitions \
    --steps "${STEPS300S:-3000}" --lr 2e-4 --seed 9 --smooth-strides 1,4,16 \
    --high-noise-share 0.2 --high-noise-from 0.95 --start-weight 8 --threads "${THREADS:-2}" \
    --quiet $R > runs/cpu300-start.log 2>&1 &
  echo "fine-tuning in the background: tail -f runs/cpu300-start/loss.jsonl"
  exit 0
fi
if [ "${STAGE:-}" = orbit ]; then
  nohup cinecam train --config cpu60 --data data/paper60 --out runs/cpu60-orbit \
    --init-from runs/cpu60-hold/checkpoint.safetensors --hold-channel --steps "${STEPSO:-18000}" \
    --lr 2e-4 --smooth-strides 1,4,16 --oversample movement=orbit:3 --threads 2 --quiet $R \
    > runs/cpu60-orbit.log 2>&1 &
  echo "fine-tuning in the background: tail -f runs/cpu60-orbit/loss.jsonl"
  exit 0
fi
if [ "${STAGE:-}" = hold ]; then
  # stage 4 of cinecam-60: grow the hold-flag channel (the network marks where a move ends;
  # the pipeline holds the pose from there) and fine-tune stage 3's EMA weights with it
  nohup cinecam train --config cpu60 --data data/paper60 --out runs/cpu60-hold \
    --init-from runs/cpu60-drift/checkpoint.safetensors --hold-channel --steps "${STEPSH:-20000}" \
    --lr 3e-4 --smooth-strides 1,4,16 --threads 2 --quiet $R > runs/cpu60-hold.log 2>&1 &
  echo "fine-tuning in the background: tail -f runs/cpu60-hold/loss.jsonl"
  exit 0
fi
if [ "${STAGE:-}" = drift ]; then
  # stage 3 of cinecam-60: fine-tune stage 2 at a lower peak with the temporal-difference loss
  # also at strides 4 and 16, against the slow drift of the static padding after a move
  nohup cinecam train --config cpu60 --data data/paper60 --out runs/cpu60-drift \
    --init-from runs/cpu60-ft/checkpoint.safetensors --steps "${STEPSD:-16000}" --lr 2.5e-4 \
    --smooth-strides 1,4,16 --threads 2 --quiet $R > runs/cpu60-drift.log 2>&1 &
  echo "fine-tuning in the background: tail -f runs/cpu60-drift/loss.jsonl"
  exit 0
fi
if [ "${STAGE:-}" = finetune ]; then
  # stage 2 of cinecam-60: fine-tune from stage 1 with both cores (keyframes kept in the
  # guidance null condition; a new linear-decay schedule from a lower peak)
  nohup cinecam train --config cpu60 --data data/paper60 --out runs/cpu60-ft \
    --init-from runs/cpu60/checkpoint.safetensors --steps "${STEPSFT:-18000}" --lr 5e-4 \
    --threads 2 --quiet $R > runs/cpu60-ft.log 2>&1 &
  echo "fine-tuning in the background: tail -f runs/cpu60-ft/loss.jsonl"
  exit 0
fi
nohup cinecam train --config cpu --data data/paper300 --out runs/cpu300 --steps "$STEPS300" --threads 1 --quiet $R > runs/cpu300.log 2>&1 &
nohup cinecam train --config cpu60 --data data/paper60 --out runs/cpu60 --steps "$STEPS60" --threads 1 --quiet $R > runs/cpu60.log 2>&1 &
echo "training in the background: tail -f runs/cpu300/loss.jsonl runs/cpu60/loss.jsonl"
echo "when runs/cpu60 has finished: STAGE=finetune bash scripts/train_shipped.sh"
