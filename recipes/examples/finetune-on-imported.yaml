# Fine-tune the shipped cinecam-60 on imported real shots (E.T. here; DataDoP the same way):
#   cinecam data import et ET_DIR --out data/et --frames 60
#   cinecam train --recipe recipes/examples/finetune-on-imported.yaml --out runs/finetune-et
#   cinecam generate "The camera trucks left." --model runs/finetune-et -o shot.json
# The stage starts from cinecam-60's generation weights and keeps its feature and text scales.
# To keep the synthetic grammar too, train on a mix and weight the real shots up:
#   data: {mix: [{preset: paper, seed: 0}, {path: data/et}]}   and   oversample: ["source=et:3"]
name: cinecam-60-et
config: cpu60
init: cinecam-60
data: {path: data/et}
sampling:
  guidance: 2.0
  guidance_interval: [0.1, 0.9]
stages:
  - name: finetune
    # cinecam-60's network and conditioning: the hold channel, keyframes in the null
    # condition, a caption split into its transitions' clauses
    hold_channel: true
    keyframes_in_null: true
    text_clauses: transitions
    start_weight: 8
    end_weight: 24
    steps: 2000
    lr: 5.0e-5
