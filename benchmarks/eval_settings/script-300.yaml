# cinecam-300's script-to-camera report: 2,000 samples, MultiModality on 10 prompts x 50.
sizes: {n_fid: 2000, n_mm_prompts: 10, n_mm_samples: 50}
