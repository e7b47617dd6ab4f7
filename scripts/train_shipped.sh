#!/usr/bin/env bash
# Train cinecam's shipped models on this machine's CPU (2 cores): data, then both models at once,
# one thread each, in the background; logs in runs/*.log. Resumable: rerun with RESUME=1.
# cinecam-60 has a second stage (STAGE=finetune), run once runs/cpu60 has finished, a third
# (STAGE=drift) from runs/cpu60-ft, a fourth (STAGE=hold) from runs/cpu60-drift, and a fifth
# (STAGE=orbit: orbits drawn 3x as often) from runs/cpu60-hold and a sixth (STAGE=clauses: a change
# "from A to B" cut into two condition tokens) from runs/cpu60-hold, and the shipped chain's
# sixth stage (STAGE=end60 STARTW=8: each shot's held end and its first frames weighted up) from
# the shipped stage 5, and two runs from the shipped stage 6 (STAGE=slow60: slow dollies drawn
# more often; STAGE=noise60: more timesteps from the top of the schedule), whose weight average
# is the shipped seventh (STAGE=average60: no training);
# cinecam-300 a second
# (STAGE=hold300) from runs/cpu300, a third (STAGE=long300) from runs/cpu300-hold and a fourth
# (STAGE=clauses300, the same text front end as STAGE=clauses) from runs/cpu300-long, a fifth
# (STAGE=more300, stage 4 continued) from the shipped stage-4 cinecam-300 and a sixth
# (STAGE=noise300: half the timesteps from the top 5% of the schedule) from the stage-5 one and
# a seventh (STAGE=settle300: a fifth of them, at a lower peak) from the stage-6 one and an eighth
# (STAGE=start300: the first frames weighted more, where a prompt names the start framing) from
# the stage-7 one and a ninth (STAGE=start300b: the same, with twice the weight, at a lower peak)
# from the stage-8 one and a tenth (STAGE=start300c: the same, with pans and orbits, whose
# start views spread most, drawn more often) from the stage-9 one and an eleventh
# (STAGE=start300d: the same with pull-outs drawn more often too, at a lower peak; tried, not
# shipped) from the stage-10 one, and a twelfth (STAGE=start300e: stage 10's recipe with shots
# that start on a close-up, the narrowest start band, drawn twice as often; not shipped alone)
# from the stage-10 one, and a thirteenth (STAGE=start300f: the same with long-shot starts drawn
# twice as often too) from stage 12's run, and a fourteenth (STAGE=start300g: the same with the
# captions holding the start-scale phrases it confused drawn more often) from the stage-13 one,
# and a fifteenth (STAGE=start300h: pans drawn four times as often and the path-shape loss;
# tried, not shipped) and a sixteenth (STAGE=start300i: the same without the path-shape loss)
# and an eighteenth (STAGE=start300j: the long band's own phrases drawn more often too)
# from the stage-14 one, and a nineteenth (STAGE=start300k, shipped: pans that open on an
# extreme long shot drawn more often too) from the stage-18 one, and a twentieth
# (STAGE=start300l: the path-shape loss on the pans alone; tried) from the stage-19 one, and a
# twenty-first (STAGE=start300m: stage 19's recipe again; tried) from the stage-20 run, and a
# twenty-second (STAGE=start300n: the same for longer, with a weak path-shape loss on the pans;
# tried) from the stage-21 one, and a twenty-third (STAGE=average300, shipped: no training, the
# weight average of stages 19 and 21), and a twenty-fourth (STAGE=long300b, shipped: stage 19's
# recipe for 6,000 steps) from the stage-23 one, and a twenty-sixth (STAGE=end300: the same with
# cinecam-60's end weight) from the stage-24 one, and a twenty-seventh (STAGE=end300b: stage 26's
# recipe for 4,000 more steps; tried, not shipped) from the stage-26 one.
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

# finetune OUT INIT ARGS...: fine-tune INIT's EMA weights into runs/OUT in the background (log
# runs/OUT.log), with `cinecam train` ARGS; RESUME=1 resumes runs/OUT.
finetune() {
  local out=$1 init=$2
  shift 2
  nohup cinecam train --out "runs/$out" --init-from "$init" "$@" --quiet $R > "runs/$out.log" 2>&1 &
  echo "fine-tuning in the background: tail -f runs/$out/loss.jsonl"
  exit 0
}
# keep_shipped FILE STEPS: copy the shipped cinecam-300 to runs/FILE before a stage starts from it,
# so that shipping the new model cannot overwrite the weights it started from. Only the stage of
# STEPS training steps in all may be copied: in a fresh clone the shipped model is the last
# stage, and a stage that starts from an earlier one is refused (run the stages in order,
# shipping each, or put that stage's weights in runs/FILE).
keep_shipped() {
  [ -f "runs/$1" ] && return 0
  local have
  have=$(python -c "import json; print(json.load(open('src/cinecam/assets/models/cinecam-300.json'))['steps'])")
  if [ "$have" != "$2" ]; then
    echo "runs/$1 is missing, and the shipped cinecam-300 ($have steps) is not the stage this one starts from ($2 steps): run the stages in order, shipping each" >&2
    exit 2
  fi
  cp src/cinecam/assets/models/cinecam-300.safetensors "runs/$1"
}
# from_git FILE COMMIT [MODEL]: put the MODEL (default cinecam-300) shipped at COMMIT in runs/FILE
# unless it is there (a stage's start, when the shipped model has moved on: its step count alone
# no longer names it)
from_git() {
  [ -f "runs/$1" ] && return 0
  git show "$2:src/cinecam/assets/models/${3:-cinecam-300}.safetensors" > "runs/$1.tmp"
  mv "runs/$1.tmp" "runs/$1"
}
C300=(--config cpu --data data/paper300 --hold-channel --smooth-strides 1,4,16)
C60=(--config cpu60 --data data/paper60)
# cinecam-60 stage 6's recipe (STAGE=end60, with its end and start weights), which the stages
# tried from stage 6's weights keep with its shipped weights (STAGE=slow60, STAGE=noise60)
END60=(--hold-channel --text-clauses transitions --steps "${STEPSE:-4000}" --lr 2e-4
  --smooth-strides 1,4,16 --threads "${THREADS:-1}")
STAGE6_WEIGHTS=(--end-weight 24 --start-weight 8)
# stage 9's recipe, which stages 10 and 11 keep: the change cut, a fifth of the timesteps from the
# top 5% of the schedule, the first frames weighted up to 17 times a later frame's
START16=(--text-clauses transitions --high-noise-share 0.2 --high-noise-from 0.95 --start-weight 16)
T=(--threads "${THREADS:-2}")
# stage 14's caption rules: start-scale phrases that stage 13 read as their neighbour band's
PHRASES="sentence=a wide shot:2,sentence=a close-up:2,sentence=a closeup:2"
PHRASES+=",sentence=a very wide shot:1.5,sentence=an extreme wide shot:1.5"
PHRASES+=",sentence=an extreme close-up:1.5,sentence=an extreme closeup:1.5"
# stage 18's: the long band's own phrases, which stage 14 read farther than stage 13
LONGPHRASES="sentence=a long shot:1.5,sentence=a full shot:1.5,sentence=a full-body shot:1.5"
# stage 19's oversampling (pans, orbits, close-up and long starts, stages 14 and 18's phrases,
# the pans that open on an extreme long shot), which every later cinecam-300 stage keeps
OVER19=(--oversample "movement=pan:2,movement=orbit:1.5,scale_start=close_up:2,scale_start=long:2,${PHRASES},${LONGPHRASES},movement=pan&scale_start=extreme_long:4")
# end_stage300 OUT FILE STEPS_IN_ALL STEPS SEED: stage 24's recipe (stage 19's oversampling, the
# high-noise share, start weight 16) with the end weight ENDW (24) for STEPS steps at peak lr
# 1e-4, seed SEED, from runs/FILE (the shipped stage of STEPS_IN_ALL steps, kept by
# keep_shipped) into runs/OUT: stages 26 (STAGE=end300) and 27 (STAGE=end300b)
end_stage300() {
  keep_shipped "$2" "$3"
  finetune "$1" "runs/$2" "${C300[@]}" "${START16[@]}" --end-weight "${ENDW:-24}" --steps "$4" \
    --lr 1e-4 --seed "$5" "${OVER19[@]}" "${T[@]}"
}
case "${STAGE:-}" in
  hold300)
    # stage 2 of cinecam-300: grow the hold channel and fine-tune stage 1's EMA weights with
    # keyframes in the guidance null condition and the difference strides of cinecam-60
    finetune cpu300-hold runs/cpu300/checkpoint.safetensors "${C300[@]}" \
      --steps "${STEPS300H:-10000}" --lr 5e-4 --threads 2 ;;
  long300)
    # stage 3 of cinecam-300: continue stage 2's EMA weights (a new warmup and linear decay from
    # a lower peak, another seed for the batches and noise); stage 2 ended with the loss still
    # falling
    finetune cpu300-long runs/cpu300-hold/checkpoint.safetensors "${C300[@]}" \
      --steps "${STEPS300L:-20000}" --lr 3e-4 --seed 3 --threads 2 ;;
  clauses)
    # stage 5 of cinecam-60: the text front end cuts each scale / view change into its start and
    # its end clause (--text-clauses transitions; docs/MODEL.md), fine-tuned from stage 4's EMA
    finetune cpu60-clauses runs/cpu60-hold/checkpoint.safetensors "${C60[@]}" --hold-channel \
      --text-clauses transitions --steps "${STEPSC:-14000}" --lr 3e-4 --seed 4 \
      --smooth-strides 1,4,16 --threads 2 ;;
  clauses300)
    # stage 4 of cinecam-300: STAGE=clauses's change of condition tokens, from stage 3's EMA
    finetune cpu300-clauses runs/cpu300-long/checkpoint.safetensors "${C300[@]}" \
      --text-clauses transitions --steps "${STEPS300C:-6000}" --lr 3e-4 --seed 5 "${T[@]}" ;;
  more300)
    # stage 5 of cinecam-300: stage 4's recipe continued from the shipped weights (stage 4 ended
    # with the loss still falling)
    keep_shipped cinecam-300-stage4.safetensors 41700
    finetune cpu300-more runs/cinecam-300-stage4.safetensors "${C300[@]}" \
      --text-clauses transitions --steps "${STEPS300M:-6000}" --lr 3e-4 --seed 6 "${T[@]}" ;;
  noise300)
    # stage 6 of cinecam-300: at pure noise stage 5 ignored the text's orbit direction (an
    # orbit's turn is readable from x_t by t / T = 0.95 on 300 frames, so uniform timesteps
    # taught it to read x_t); half of each batch's timesteps now come from t / T in [0.95, 1)
    keep_shipped cinecam-300-stage5.safetensors 47700
    finetune cpu300-noise runs/cinecam-300-stage5.safetensors "${C300[@]}" \
      --text-clauses transitions --steps "${STEPS300N:-3000}" --lr 3e-4 --seed 7 \
      --high-noise-share 0.5 --high-noise-from 0.95 "${T[@]}" ;;
  settle300)
    # stage 7 of cinecam-300: stage 6 read the direction from the words but lost start-view
    # precision; 2,000 steps more at peak lr 2e-4 with a fifth of the timesteps from the top 5%
    keep_shipped cinecam-300-stage6.safetensors 50700
    finetune cpu300-settle runs/cinecam-300-stage6.safetensors "${C300[@]}" \
      --text-clauses transitions --steps "${STEPS300S:-2000}" --lr 2e-4 --seed 8 \
      --high-noise-share 0.2 --high-noise-from 0.95 "${T[@]}" ;;
  start300)
    # stage 8 of cinecam-300: stage 7 started push-ins too far away (its start framing is one
    # frame, its end framing the whole held padding); 3,000 steps with the first 15 frames
    # weighted more
    keep_shipped cinecam-300-stage7.safetensors 52700
    finetune cpu300-start runs/cinecam-300-stage7.safetensors "${C300[@]}" \
      --text-clauses transitions --steps "${STEPS300W:-3000}" --lr 2e-4 --seed 9 \
      --high-noise-share 0.2 --high-noise-from 0.95 --start-weight 8 "${T[@]}" ;;
  start300b)
    # stage 9 of cinecam-300: stage 8 still started 15% of its shots off the named scale and view
    # (push-ins too far, pans and orbits spread around the view); the start weight doubled, at a
    # lower peak
    keep_shipped cinecam-300-stage8.safetensors 55700
    finetune cpu300-start2 runs/cinecam-300-stage8.safetensors "${C300[@]}" "${START16[@]}" \
      --steps "${STEPS300B:-3000}" --lr 1.5e-4 --seed 10 "${T[@]}" ;;
  start300c)
    # stage 10 of cinecam-300: stage 9 still started pans off the named view in 42% of its
    # shots and orbits in 30%, spread both ways around it; stage 9's recipe with pans drawn
    # twice and orbits 1.5 times as often
    keep_shipped cinecam-300-stage9.safetensors 58700
    finetune cpu300-start3 runs/cinecam-300-stage9.safetensors "${C300[@]}" "${START16[@]}" \
      --steps "${STEPS300C:-3000}" --lr 1.5e-4 --seed 11 \
      --oversample movement=pan:2,movement=orbit:1.5 "${T[@]}" ;;
  start300d)
    # stage 11 of cinecam-300 (tried, not shipped: within a point of stage 10 on data/eval300,
    # push-ins' start scale traded for pull-outs'; docs/MODEL.md, "The start pose"): stage 10
    # started pans and orbits on the named view more often but pull-outs on the named scale
    # less (its oversampling took them from 16.7% to 13.4% of a batch); stage 10's recipe with
    # pull-outs drawn 1.5 times as often too, at a lower peak
    keep_shipped cinecam-300-stage10.safetensors 61700
    finetune cpu300-start4 runs/cinecam-300-stage10.safetensors "${C300[@]}" "${START16[@]}" \
      --steps "${STEPS300D:-3000}" --lr 1e-4 --seed 12 \
      --oversample movement=pan:2,movement=orbit:1.5,movement=pull_out:1.5 "${T[@]}" ;;
  start300e)
    # stage 12 of cinecam-300 (not shipped alone: its push-ins' start scale fell as much as
    # its close-ups' rose; docs/MODEL.md, "The start pose"): stage 10 missed the named start
    # scale most on shots that start on a close-up (its band, 0.2 h to 0.3 h, is the
    # narrowest; by_scale_start of benchmarks/results/attribute_steps-300*.json); stage 10's
    # recipe with those shots drawn twice as often. Once stage 13 is shipped, stage 10's
    # weights come from git: git show 84ed858:src/cinecam/assets/models/cinecam-300.safetensors
    # > runs/cinecam-300-stage10.safetensors
    keep_shipped cinecam-300-stage10.safetensors 61700
    finetune cpu300-start5 runs/cinecam-300-stage10.safetensors "${C300[@]}" "${START16[@]}" \
      --steps "${STEPS300E:-3000}" --lr 1.5e-4 --seed 13 \
      --oversample movement=pan:2,movement=orbit:1.5,scale_start=close_up:2 "${T[@]}" ;;
  start300f)
    # stage 13 of cinecam-300 (shipped): stage 12 continued with long-shot starts drawn twice
    # as often too; the start-scale misses left are the close-up and long-shot starts, most of them
    # named in words a neighbouring band shares ("a wide shot" / "an extreme wide shot";
    # benchmarks/bench_scale_phrases.py). Starts from stage 12's run (STAGE=start300e first)
    [ -f runs/cpu300-start5/checkpoint.safetensors ] || {
      echo "runs/cpu300-start5 is missing: run STAGE=start300e first" >&2
      exit 2
    }
    finetune cpu300-start6 runs/cpu300-start5/checkpoint.safetensors "${C300[@]}" "${START16[@]}" \
      --steps "${STEPS300F:-3000}" --lr 1.5e-4 --seed 14 \
      --oversample movement=pan:2,movement=orbit:1.5,scale_start=close_up:2,scale_start=long:2 \
      "${T[@]}" ;;
  start300g)
    # stage 14 of cinecam-300: stage 13's start-scale misses follow the wording, not the band
    # (benchmarks/results/scale_phrases-300.json): a long-shot start named "a wide shot" lands
    # in its band in 67% (96% as "a full-body shot"), a quarter of them as far as "a very wide
    # shot"; a close-up start named "a close-up" / "a closeup" in 66 to 68%, a quarter as near
    # as "an extreme close-up". Stage 13's recipe with the captions that hold those phrases
    # drawn twice as often and their neighbours' 1.5 times. Now that stage 14 is shipped, stage
    # 13's weights come from git: git show 354e5d1:src/cinecam/assets/models/cinecam-300.safetensors
    # > runs/cinecam-300-stage13.safetensors
    keep_shipped cinecam-300-stage13.safetensors 67700
    finetune cpu300-phrase runs/cinecam-300-stage13.safetensors "${C300[@]}" "${START16[@]}" \
      --steps "${STEPS300G:-3000}" --lr 1.5e-4 --seed 15 \
      --oversample "movement=pan:2,movement=orbit:1.5,scale_start=close_up:2,scale_start=long:2,${PHRASES}" \
      "${T[@]}" ;;
  start300h)
    # stage 15 of cinecam-300 (tried, not shipped: pans read as pans more often, the start
    # framing much less; docs/MODEL.md, "Pans read as orbits"): stage 14's pans read as orbits to the evaluator's classifier in
    # about an eighth of its shots (R Prec by class: benchmarks/results/attribute_steps-300.json,
    # "movement"): they drift sideways, where a pan keeps x and y fixed in the character's frame.
    # Stage 14's recipe with pans drawn four times as often and the path-shape loss
    # (--path-weight: the camera's displacement over each stride, relative to the distance) at
    # weight PATHW (20; 3 was tried too), into runs/cpu300-pathPATHW
    keep_shipped cinecam-300-stage14.safetensors 70700
    finetune "cpu300-path${PATHW:-20}" runs/cinecam-300-stage14.safetensors "${C300[@]}" "${START16[@]}" \
      --steps "${STEPS300H:-3000}" --lr 1.5e-4 --seed 16 --path-weight "${PATHW:-20}" \
      --oversample "movement=pan:4,movement=orbit:1.5,scale_start=close_up:2,scale_start=long:2,${PHRASES}" \
      "${T[@]}" ;;
  start300i)
    # stage 16 of cinecam-300: stage 15's recipe without the path-shape loss (stage 15 read as
    # pans more of its pans but lost start framing; docs/MODEL.md, "Pans read as orbits"), from
    # stage 14: pans drawn four times as often alone
    keep_shipped cinecam-300-stage14.safetensors 70700
    finetune cpu300-pan4 runs/cinecam-300-stage14.safetensors "${C300[@]}" "${START16[@]}" \
      --steps "${STEPS300I:-3000}" --lr 1.5e-4 --seed 16 \
      --oversample "movement=pan:4,movement=orbit:1.5,scale_start=close_up:2,scale_start=long:2,${PHRASES}" \
      "${T[@]}" ;;
  start300j)
    # stage 18 of cinecam-300: stage 14 reads "a long shot" farther than
    # stage 13 (its quick-start push-in starts long in 50% against 72%); stage 14's recipe with
    # the long band's own phrases drawn as often as their extreme neighbours' (1.5). Now that
    # stage 19 is shipped, stage 14's weights come from git: git show
    # d1a6a5b:src/cinecam/assets/models/cinecam-300.safetensors > runs/cinecam-300-stage14.safetensors
    keep_shipped cinecam-300-stage14.safetensors 70700
    finetune cpu300-longphrase runs/cinecam-300-stage14.safetensors "${C300[@]}" "${START16[@]}" \
      --steps "${STEPS300J:-3000}" --lr 1.5e-4 --seed 17 \
      --oversample "movement=pan:2,movement=orbit:1.5,scale_start=close_up:2,scale_start=long:2,${PHRASES},${LONGPHRASES}" \
      "${T[@]}" ;;
  start300k)
    # stage 19 of cinecam-300: stage 18's pans read as orbits mostly when they open on an extreme
    # long shot (70% right there, 96% at every other start scale: benchmarks/bench_pan_paths.py
    # --by scale_start). There the distance bounds make the pan pass the character at a nearly
    # fixed distance, a chord that differs from an orbit's arc by a few per cent of the
    # distance. Stage 18's recipe with those pans drawn four times as often again. Stage 18's
    # weights were never shipped alone: ship its run first (python scripts/ship_model.py
    # runs/cpu300-longphrase cinecam-300 --guidance-interval 0,0.95 --guidance-start 0.05,1),
    # or put them in runs/cinecam-300-stage18.safetensors
    keep_shipped cinecam-300-stage18.safetensors 73700
    finetune cpu300-elpan runs/cinecam-300-stage18.safetensors "${C300[@]}" "${START16[@]}" \
      --steps "${STEPS300K:-3000}" --lr 1.5e-4 --seed 18 \
      "${OVER19[@]}" \
      "${T[@]}" ;;
  start300l)
    # stage 20 of cinecam-300 (tried): the path-shape loss of stage 15 (weight PATHW, 20) on the
    # pans alone (--path-only movement=pan): on every shot it had cost 4 to 6 points of framing.
    # Stage 19's recipe otherwise, from stage 19, into runs/cpu300-panpathPATHW
    keep_shipped cinecam-300-stage19.safetensors 76700
    finetune "cpu300-panpath${PATHW:-20}" runs/cinecam-300-stage19.safetensors "${C300[@]}" "${START16[@]}" \
      --steps "${STEPS300L:-3000}" --lr 1.5e-4 --seed 19 --path-weight "${PATHW:-20}" --path-only movement=pan \
      "${OVER19[@]}" \
      "${T[@]}" ;;
  start300m)
    # stage 21 of cinecam-300 (tried): stage 20 read 95% of its pans as pans but lost the
    # framing of the other movements (push-ins' start scale 93% -> 74%); 1,500 steps of stage
    # 19's recipe without the path loss from stage 20's run, to give the framing back
    finetune cpu300-panpath-cool runs/cpu300-panpath20/checkpoint.safetensors "${C300[@]}" "${START16[@]}" \
      --steps "${STEPS300M:-1500}" --lr 1e-4 --seed 20 \
      "${OVER19[@]}" \
      "${T[@]}" ;;
  start300n)
    # stage 22 of cinecam-300 (tried): stage 21 was still taking back the framing that stage 20's path
    # loss had cost (on the 600, push-ins that start too far 26% -> 10%, scale start 82.7 ->
    # 88.0%) when its 1,500 steps ended. 3,000 more steps of the same recipe from stage 21, with
    # the path-shape loss on the pans at a quarter of stage 20's weight (PATHW, 5) to keep their
    # shape (stage 21 read 95% of the held-out pans as pans; stage 19, without it, 90%). Stage
    # 21's weights come from git (stage 23, the average, has the same step count)
    from_git cinecam-300-stage21.safetensors 05c9a89
    finetune "cpu300-panpath${PATHW:-5}-long" runs/cinecam-300-stage21.safetensors "${C300[@]}" "${START16[@]}" \
      --steps "${STEPS300N:-3000}" --lr 1e-4 --seed 21 --path-weight "${PATHW:-5}" --path-only movement=pan \
      "${OVER19[@]}" \
      "${T[@]}" ;;
  long300b)
    # stage 24 of cinecam-300 (shipped) from the shipped stage 23: its loss was
    # still falling through the long stages, and every stage since 14 ran 1,500 to 3,000
    # steps. Stage 19's recipe (without a path-shape loss) for STEPS300P (6,000) steps at peak
    # lr 1e-4, seed 24, into runs/cpu300-long2
    keep_shipped cinecam-300-stage23.safetensors 81200
    finetune cpu300-long2 runs/cinecam-300-stage23.safetensors "${C300[@]}" "${START16[@]}" \
      --steps "${STEPS300P:-6000}" --lr 1e-4 --seed 24 \
      "${OVER19[@]}" \
      "${T[@]}" ;;
  end300)
    # stage 26 of cinecam-300 (shipped) from the shipped stage 24: its push-ins "to a close-up"
    # end past the close-up (prompt_cuts.json), the weakness that cinecam-60 stage 6's end
    # weight narrowed (STAGE=end60). Stage 24's recipe with --end-weight 24 for STEPS300E (5,000)
    # steps at peak lr 1e-4, seed 26, into runs/cpu300-end
    end_stage300 cpu300-end cinecam-300-stage24.safetensors 87200 "${STEPS300E:-5000}" 26 ;;
  end300b)
    # stage 27 of cinecam-300 (tried, not shipped) from the shipped stage 26: stages 24 and 26
    # each bought one to two points of framing with an hour of CPU, and its bare and slow
    # push-ins "to a close-up" still end past it. Stage 26's recipe (end weight and all) for
    # STEPS300F (4,000) more steps at peak lr 1e-4, seed 27, into runs/cpu300-end2; its ends
    # went back (docs/MODEL.md, "More of the end weight")
    end_stage300 cpu300-end2 cinecam-300-stage26.safetensors 92200 "${STEPS300F:-4000}" 27 ;;
  average300)
    # stage 23 of cinecam-300: no training. Stage 21 read pans best (95%, stage 19 90%) and
    # stage 19 framed the start best (scale start 89.7%, stage 21 89.2%); both are fine-tuned
    # from one chain, and the equal-weight average of their EMA weights ("model soup") keeps
    # most of each (docs/MODEL.md, "Averaging stages"). Both members' weights come from git
    # when runs/ lacks them (the commits that shipped them)
    from_git cinecam-300-stage19.safetensors 2c6387c
    from_git cinecam-300-stage21.safetensors 05c9a89
    python scripts/ship_model.py cinecam-300 --average runs/cinecam-300-stage19.safetensors \
      runs/cinecam-300-stage21.safetensors --guidance-interval 0,0.95 --guidance-start 0.05,1 \
      --note "Stage 23 (STAGE=average300): no training; the equal-weight average of the EMA weights of stage 19 (runs/cinecam-300-stage19.safetensors, 76,700 steps) and stage 21 (runs/cinecam-300-stage21.safetensors, 81,200 steps), whose chains share stages 1 to 19."
    exit 0 ;;
  end60)
    # stage 6 of cinecam-60: stage 5 ended moves past the named end framing (a push-in "to a
    # close-up" ended on one in 41% of the samples, 16% when slow, 81% when fast:
    # benchmarks/bench_end_pose.py): a slow move holds its end for few frames, so a uniform loss
    # weighs its end pose little. Each shot's held end now gets the same extra weight, ENDW x 3
    # frames' worth, however long it holds (--end-weight; docs/MODEL.md, "The end pose").
    # Shipped: ENDW=24 STARTW=8 (runs/cpu60-end-start8), STARTW adding stage 8 of cinecam-300's
    # start weight, since the end weight alone cost a point of start framing. Tried: ENDW=24
    # alone (runs/cpu60-end, shipped first, now stage 6a), ENDW=8 and ENDW=0, the same steps
    # without the weight (runs/cpu60-end8, runs/cpu60-end0). Stage 5's weights come from git
    # (the commit that last wrote them)
    from_git cinecam-60-stage5.safetensors 2940de3 cinecam-60
    W=${ENDW:-24} S=${STARTW:-0} OUT=cpu60-end
    [ "$W" = 24 ] || OUT="cpu60-end$W"
    [ "$S" = 0 ] || OUT="$OUT-start$S"
    finetune "$OUT" runs/cinecam-60-stage5.safetensors "${C60[@]}" "${END60[@]}" --seed 6 \
      --end-weight "$W" --start-weight "$S" ;;
  slow60)
    # a seventh stage of cinecam-60 (tried) from the shipped stage 6: slow push-ins and pull-outs
    # still end past the named framing, the farther past the longer they move (docs/MODEL.md,
    # "Slow moves: the end goes with the stop"); they are drawn SLOWX times as often, with stage
    # 6's weights. Tried: SLOWX=3 (runs/cpu60-slow3), not shipped alone: half of stage 7
    # (STAGE=average60)
    from_git cinecam-60-stage6.safetensors 89b1c59 cinecam-60
    X=${SLOWX:-3}
    finetune "cpu60-slow$X" runs/cinecam-60-stage6.safetensors "${C60[@]}" "${END60[@]}" \
      "${STAGE6_WEIGHTS[@]}" --seed 7 \
      --oversample "velocity=slow&movement=push_in:$X,velocity=slow&movement=pull_out:$X" ;;
  noise60)
    # a seventh stage of cinecam-60 from the shipped stage 6: the slow push-ins from a long shot
    # to a close-up end past it, and a prompt's angle and screen clauses take the end nearer;
    # the one-step x0 estimate already ends 3 to 4.5% too near at t / T >= 0.7 with a low-angle
    # sentence (docs/MODEL.md, "Which clause"), where the text alone sets the end framing.
    # NOISEP of each batch's timesteps (default 0.25) are drawn from t / T in [0.7, 1), with
    # stage 6's weights. Tried: NOISEP=0.25 (runs/cpu60-noise0.25): the bias stayed, not shipped
    # alone: half of stage 7 (STAGE=average60)
    from_git cinecam-60-stage6.safetensors 89b1c59 cinecam-60
    P=${NOISEP:-0.25}
    finetune "cpu60-noise$P" runs/cinecam-60-stage6.safetensors "${C60[@]}" "${END60[@]}" \
      "${STAGE6_WEIGHTS[@]}" --seed 8 \
      --high-noise-share "$P" --high-noise-from 0.7 ;;
  average60)
    # stage 7 of cinecam-60: no training. The two stages tried from stage 6, STAGE=slow60
    # (SLOWX=3: slow dollies drawn three times as often, runs/cpu60-slow3) and STAGE=noise60
    # (NOISEP=0.25: a quarter of the timesteps from t / T >= 0.7, runs/cpu60-noise0.25), each
    # moved the hand prompts' end framings both ways; the equal-weight average of their EMA weights
    # ("model soup", as STAGE=average300) keeps what each gained (docs/MODEL.md, "Averaging the
    # stage-7 runs"). Train both first; each is shipped to a folder of its own, then averaged,
    # under stage 6's card note (from the commit that shipped stage 6) with stage 7's added. Its
    # guidance interval was then re-measured and recorded with `ship_model.py --defaults` (the
    # card's defaults_chosen_by)
    C="bash scripts/train_shipped.sh; then STAGE=finetune, STAGE=drift, STAGE=hold, STAGE=clauses,"
    C+=" STAGE=end60 STARTW=8, STAGE=slow60 SLOWX=3 and STAGE=noise60 NOISEP=0.25 bash"
    C+=" scripts/train_shipped.sh"
    for m in slow3:cpu60-slow3 noise:cpu60-noise0.25; do
      [ -f "runs/stage7-60-${m%%:*}/cinecam-60.safetensors" ] || python scripts/ship_model.py \
        "runs/${m#*:}" cinecam-60 --out-dir "runs/stage7-60-${m%%:*}" --guidance-interval 0.1,0.9 \
        --command "$C"
    done
    NOTE6=$(git show 89b1c59:src/cinecam/assets/models/cinecam-60.json \
      | python -c 'import json, sys; print(json.load(sys.stdin)["note"])')
    python scripts/ship_model.py cinecam-60 --average runs/stage7-60-slow3/cinecam-60.safetensors \
      runs/stage7-60-noise/cinecam-60.safetensors --guidance-interval 0.1,0.9 \
      --machine "Intel(R) Xeon(R) Processor, 2 cores, cpu, 2 torch thread(s) per run (stages 6 and 7: 1 thread)" \
      --note "$NOTE6 Stage 7 (STAGE=average60): no training; the equal-weight average of the EMA weights of two 4,000-step runs from the shipped stage 6's EMA weights with its recipe and seeds 7 and 8, each on 1 thread beside other work, uninterrupted: STAGE=slow60 SLOWX=3 (runs/cpu60-slow3: slow push-ins and pull-outs drawn three times as often) and STAGE=noise60 NOISEP=0.25 (runs/cpu60-noise0.25: a quarter of the timesteps from t / T in [0.7, 1)). The card's stages list both runs; their chains share stages 1 to 6."
    exit 0 ;;
  orbit)
    finetune cpu60-orbit runs/cpu60-hold/checkpoint.safetensors "${C60[@]}" --hold-channel \
      --steps "${STEPSO:-18000}" --lr 2e-4 --smooth-strides 1,4,16 \
      --oversample movement=orbit:3 --threads 2 ;;
  hold)
    # stage 4 of cinecam-60: grow the hold-flag channel (the network marks where a move ends;
    # the pipeline holds the pose from there) and fine-tune stage 3's EMA weights with it
    finetune cpu60-hold runs/cpu60-drift/checkpoint.safetensors "${C60[@]}" --hold-channel \
      --steps "${STEPSH:-20000}" --lr 3e-4 --smooth-strides 1,4,16 --threads 2 ;;
  drift)
    # stage 3 of cinecam-60: fine-tune stage 2 at a lower peak with the temporal-difference loss
    # also at strides 4 and 16, against the slow drift of the static padding after a move
    finetune cpu60-drift runs/cpu60-ft/checkpoint.safetensors "${C60[@]}" \
      --steps "${STEPSD:-16000}" --lr 2.5e-4 --smooth-strides 1,4,16 --threads 2 ;;
  finetune)
    # stage 2 of cinecam-60: fine-tune from stage 1 with both cores (keyframes kept in the
    # guidance null condition; a new linear-decay schedule from a lower peak)
    finetune cpu60-ft runs/cpu60/checkpoint.safetensors "${C60[@]}" \
      --steps "${STEPSFT:-18000}" --lr 5e-4 --threads 2 ;;
  "") ;;
  *)
    echo "unknown STAGE=$STAGE" >&2
    exit 2 ;;
esac
nohup cinecam train --config cpu --data data/paper300 --out runs/cpu300 --steps "$STEPS300" --threads 1 --quiet $R > runs/cpu300.log 2>&1 &
nohup cinecam train --config cpu60 --data data/paper60 --out runs/cpu60 --steps "$STEPS60" --threads 1 --quiet $R > runs/cpu60.log 2>&1 &
echo "training in the background: tail -f runs/cpu300/loss.jsonl runs/cpu60/loss.jsonl"
echo "when runs/cpu60 has finished: STAGE=finetune bash scripts/train_shipped.sh"
