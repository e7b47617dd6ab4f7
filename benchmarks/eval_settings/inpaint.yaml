# keyframes-2000.yaml with the paper's inpainting baseline instead of keyframe conditioning.
sizes: {n_fid: 2000, n_pairs_same_kf: 400}
sampling: {keyframe_mode: inpaint}
