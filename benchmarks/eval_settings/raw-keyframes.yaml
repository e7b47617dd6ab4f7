# keyframes-2000.yaml, scoring the network's own keyframes: no snap, no projection.
sizes: {n_fid: 2000, n_pairs_same_kf: 400}
sampling: {snap_keyframes: false}
