# The motion and prompt checks (keyframe_jerk, seams, velocity, prompts): 1,000 held-out
# descriptions per check, 32 samples per filmmaker prompt.
sizes: {n_checks: 1000, n_prompt_samples: 32}
