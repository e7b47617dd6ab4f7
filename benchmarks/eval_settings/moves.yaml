# The film moves (the moves protocol) on a held-out film-grammar set of 600 sequences:
#   cinecam data generate --sequences 600 --grammar film --seed 12345 --frames 60 --out data/film60
#   cinecam evaluate --model cinecam-60 --data data/film60 moves \
#     --settings benchmarks/eval_settings/moves.yaml --replications 1 --threads 1 \
#     --out benchmarks/results/eval/cinecam-60-moves.md --out benchmarks/results/eval/cinecam-60-moves.json
# n_moves 600 on a 600-sequence set: every reference caption once.
sizes: {n_moves: 600}
