# cinecam-60, the default model: cinecam train --recipe recipes/cinecam-60.yaml --out runs/cinecam-60
# Each stage keeps its parent's settings (`from`, default the stage above) unless it restates them.
name: cinecam-60
config: cpu60
data: {preset: paper, seed: 0, frames: 60}
sampling:
  guidance: 2.0
  guidance_interval: [0.1, 0.9]
stages:
  - name: base
    steps: 8000
    keyframes_in_null: false
  - name: finetune
    # shipped run: its schedule was 24,000 steps long until step 8,430, then 18,000
    steps: 18000
    lr: 5.0e-4
    keyframes_in_null: true
  - name: drift
    steps: 16000
    stop_at: 5781
    lr: 2.5e-4
    smooth_strides: [1, 4, 16]
  - name: hold
    hold_channel: true
    steps: 20000
    lr: 3.0e-4
  - name: clauses
    text_clauses: transitions
    steps: 14000
    seed: 4
  - name: end
    steps: 4000
    lr: 2.0e-4
    seed: 6
    start_weight: 8
    end_weight: 24
  - name: noise
    from: end
    seed: 8
    high_noise_share: 0.25
    high_noise_from: 0.7
  - name: slow
    from: end
    seed: 7
    oversample:
      - velocity=slow&movement=push_in:3
      - velocity=slow&movement=pull_out:3
  - name: soup
    average: {slow: 0.5, noise: 0.5}
