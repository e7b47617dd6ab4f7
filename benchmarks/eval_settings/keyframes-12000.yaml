# The keyframe protocols at the paper's 12,000 samples per replication, 2,000 keyframe pairs.
sizes: {n_fid: 12000, n_pairs_same_kf: 2000}
