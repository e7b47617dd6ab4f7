# The film classifier (src/cinecam/assets/classifier/classifier-film.safetensors):
#   cinecam evaluate --train-classifier --settings benchmarks/eval_settings/classifier-film.yaml \
#     --seed 0 --threads 1 --out src/cinecam/assets/classifier/classifier-film.safetensors
# 2 epochs (the 2-core machine shared: about 16 min an epoch); 22 film classes; input per frame: local (5) + lens (2) + track (4) (cinecam.eval.classifier).
classifier:
  grammar: film
  synthetic: 12000
  frames: 60
  epochs: 2
  batch_size: 128
  lr: 5.0e-4
