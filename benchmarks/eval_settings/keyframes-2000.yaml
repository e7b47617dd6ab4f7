# The keyframe protocols of the shipped reports: 2,000 samples per replication, 400 keyframe
# pairs, prompt detail on 5 shots x 30 samples (scripts/evaluate_shipped.sh).
sizes: {n_fid: 2000, n_pairs_same_kf: 400, n_detail_shots: 5, n_detail_samples: 30}
