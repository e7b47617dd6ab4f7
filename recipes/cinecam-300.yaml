# cinecam-300, 300 frames: cinecam train --recipe recipes/cinecam-300.yaml --out runs/cinecam-300
# Each stage keeps its parent's settings (`from`, default the stage above) unless it restates them.
name: cinecam-300
config: cpu
data: {preset: paper, seed: 0, frames: 300}
sampling:
  guidance: 2.0
  guidance_interval: [0.0, 0.95]
  guidance_start: [0.05, 1.0]
stages:
  - name: base
    steps: 7700
    keyframes_in_null: false
  - name: hold
    hold_channel: true
    keyframes_in_null: true
    steps: 8000
    lr: 5.0e-4
    smooth_strides: [1, 4, 16]
  - name: long
    steps: 20000
    lr: 3.0e-4
    seed: 3
  - name: clauses
    text_clauses: transitions
    steps: 6000
    seed: 5
  - name: more
    seed: 6
  - name: noise
    steps: 3000
    seed: 7
    high_noise_share: 0.5
    high_noise_from: 0.95
  - name: settle
    steps: 2000
    lr: 2.0e-4
    seed: 8
    high_noise_share: 0.2
  - name: start
    steps: 3000
    seed: 9
    start_weight: 8
  - name: start2
    lr: 1.5e-4
    seed: 10
    start_weight: 16
  - name: start3
    seed: 11
    oversample: [movement=pan:2, movement=orbit:1.5]
  - name: start5
    seed: 13
    oversample: [movement=pan:2, movement=orbit:1.5, scale_start=close_up:2]
  - name: start6
    seed: 14
    oversample: [movement=pan:2, movement=orbit:1.5, scale_start=close_up:2, scale_start=long:2]
  - name: phrase
    seed: 15
    oversample:
      - movement=pan:2
      - movement=orbit:1.5
      - scale_start=close_up:2
      - scale_start=long:2
      - sentence=a wide shot:2
      - sentence=a close-up:2
      - sentence=a closeup:2
      - sentence=a very wide shot:1.5
      - sentence=an extreme wide shot:1.5
      - sentence=an extreme close-up:1.5
      - sentence=an extreme closeup:1.5
  - name: longphrase
    seed: 17
    oversample:
      - movement=pan:2
      - movement=orbit:1.5
      - scale_start=close_up:2
      - scale_start=long:2
      - sentence=a wide shot:2
      - sentence=a close-up:2
      - sentence=a closeup:2
      - sentence=a very wide shot:1.5
      - sentence=an extreme wide shot:1.5
      - sentence=an extreme close-up:1.5
      - sentence=an extreme closeup:1.5
      - sentence=a long shot:1.5
      - sentence=a full shot:1.5
      - sentence=a full-body shot:1.5
  - name: elpan
    seed: 18
    oversample:
      - movement=pan:2
      - movement=orbit:1.5
      - scale_start=close_up:2
      - scale_start=long:2
      - sentence=a wide shot:2
      - sentence=a close-up:2
      - sentence=a closeup:2
      - sentence=a very wide shot:1.5
      - sentence=an extreme wide shot:1.5
      - sentence=an extreme close-up:1.5
      - sentence=an extreme closeup:1.5
      - sentence=a long shot:1.5
      - sentence=a full shot:1.5
      - sentence=a full-body shot:1.5
      - movement=pan&scale_start=extreme_long:4
  - name: panpath
    seed: 19
    path_weight: 20
    path_only: movement=pan
  - name: panpath-cool
    steps: 1500
    lr: 1.0e-4
    seed: 20
    path_weight: 0
    path_only: null
  - name: soup
    average: {elpan: 0.5, panpath-cool: 0.5}
  - name: long2
    steps: 6000
    lr: 1.0e-4
    seed: 24
  - name: end
    steps: 5000
    seed: 26
    end_weight: 24
