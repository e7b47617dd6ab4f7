"""The camera denoiser: its config, conditioning, the transformer over frame patches and checkpoints."""

from cinecam.model.conditioning import Conditioning
from cinecam.model.denoiser import CameraDenoiser, DenoiserConfig

__all__ = ["CameraDenoiser", "Conditioning", "DenoiserConfig"]
