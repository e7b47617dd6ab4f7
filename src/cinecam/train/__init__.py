"""Training: batching with prompt augmentation, the loop, EMA and recipes."""
