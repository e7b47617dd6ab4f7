"""Samplers of the reverse process: tensors in, tensors out, never a model.

Each sampler follows the diffusers pattern: ``set_timesteps(num_inference_steps)`` returns the
descending timesteps to visit, and ``step(model_output, t, x_t, generator)`` turns the network's
output at ``t`` into the sample at the next timestep of that list (``t_prev``) plus the clean-data
estimate. After the last listed timestep the sampler steps to clean data (``t_prev = -1``,
alpha_bar = 1), so every sampler ends exactly at its final x0 estimate.

Samplers:
    DDPMSampler          ancestral sampling, Ho et al. 2020 (all T steps by default; fewer steps
                         use the respaced process of Nichol & Dhariwal 2021, section 4).
    DDIMSampler          Song, Meng, Ermon 2021, any number of steps, stochasticity eta.
    DPMSolverPPSampler   DPM-Solver++(2M), Lu et al. 2022 (arXiv:2211.01095), multistep, in the
                         data-prediction form; good from 5 to 20 steps.

Timestep spacing (``timestep_spacing``) chooses which of the T training steps a short run visits:
    "trailing" (default)  t_i = round(T - i T / N) - 1: the first step is t = T - 1 (pure noise,
                          the level the network was trained to start from), and the list ends at
                          T / N - 1. Lin et al. 2024 ("Common diffusion noise schedules and sample
                          steps are flawed", section 3.4) recommend it for few steps. Measured here
                          with the exact denoiser of Gaussian data (mean 0.3, std 0.5), DDIM, 5
                          steps, cosine schedule: trailing gives mean 0.293 (exact ODE: 0.289),
                          leading 0.257, because leading starts from N(0, I) at a timestep where
                          the data is not yet pure noise.
    "leading"             t_i = (N - 1 - i) floor(T / N): starts at T - floor(T / N) and never
                          sees the noisiest level (the original DDIM code).
    "linspace"            N values evenly spaced from T - 1 down to 0.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import torch

from cinecam.diffusion.prediction import check_prediction_type, model_predictions
from cinecam.diffusion.schedules import NoiseSchedule
from cinecam.errors import InputError, check

TIMESTEP_SPACINGS = ("trailing", "leading", "linspace")


@dataclass(frozen=True)
class StepOutput:
    """Result of one reverse step; both tensors shaped like x_t (B, T, D)."""

    prev_sample: torch.Tensor
    pred_x0: torch.Tensor


def make_timesteps(
    num_train_steps: int,
    num_inference_steps: int,
    spacing: str = "trailing",
    max_timestep: int | None = None,
) -> np.ndarray:
    """Descending, distinct timesteps for a run of ``num_inference_steps`` steps.

    Args:
        num_train_steps: T of the schedule.
        num_inference_steps: N, in [1, max_timestep + 1].
        spacing: "trailing", "leading" or "linspace" (see the module docstring).
        max_timestep: the noisiest timestep a run may start from (default T - 1); smaller values
            start from partially noised data (SDEdit-style editing, or tests from any t).

    Returns:
        int64 array (N,), descending, every entry in [0, max_timestep].
    """
    top = num_train_steps - 1 if max_timestep is None else max_timestep
    check(
        isinstance(top, int | np.integer) and 0 <= top < num_train_steps,
        f"max_timestep must be in [0, {num_train_steps - 1}], got {max_timestep}",
    )
    span = int(top) + 1  # number of training steps the run covers
    check(
        isinstance(num_inference_steps, int | np.integer) and 1 <= num_inference_steps <= span,
        f"number of sampling steps must be an integer in [1, {span}], got {num_inference_steps}",
    )
    n = int(num_inference_steps)
    if spacing == "trailing":
        steps = np.round(np.linspace(span, 0, n, endpoint=False)) - 1
    elif spacing == "leading":
        steps = (np.arange(n) * (span // n))[::-1]
    elif spacing == "linspace":
        steps = np.round(np.linspace(span - 1, 0, n))
    else:
        raise InputError(
            f"timestep_spacing {spacing!r} is unknown; choose one of {', '.join(TIMESTEP_SPACINGS)}"
        )
    return steps.astype(np.int64)


def standard_normal(like: torch.Tensor, generator: torch.Generator | None) -> torch.Tensor:
    """N(0, I) noise shaped like ``like``, drawn on the generator's device, then moved.

    Drawing on the generator's device makes a seed give the same numbers whatever the data device.
    """
    device = generator.device if generator is not None else like.device
    noise = torch.randn(like.shape, generator=generator, dtype=like.dtype, device=device)
    return noise.to(like.device)


class Sampler:
    """Shared timestep bookkeeping; subclasses implement :meth:`step`."""

    def __init__(
        self,
        schedule: NoiseSchedule,
        prediction_type: str = "eps",
        timestep_spacing: str = "trailing",
    ):
        self.schedule = schedule
        self.prediction_type = check_prediction_type(prediction_type)
        check(
            timestep_spacing in TIMESTEP_SPACINGS,
            f"timestep_spacing {timestep_spacing!r} is unknown; "
            f"choose one of {', '.join(TIMESTEP_SPACINGS)}",
        )
        self.timestep_spacing = timestep_spacing
        self.timesteps: torch.Tensor | None = None
        self._index: dict[int, int] = {}

    @property
    def num_inference_steps(self) -> int:
        """Number of steps of the current run (0 before :meth:`set_timesteps`)."""
        return 0 if self.timesteps is None else int(self.timesteps.numel())

    def set_timesteps(
        self, num_inference_steps: int, max_timestep: int | None = None
    ) -> torch.Tensor:
        """Choose the timesteps of a run and reset any per-run state.

        Args:
            num_inference_steps: number of network evaluations, in [1, T].
            max_timestep: first (noisiest) timestep, default T - 1.

        Returns:
            LongTensor (N,), descending.
        """
        steps = make_timesteps(
            self.schedule.num_train_steps, num_inference_steps, self.timestep_spacing, max_timestep
        )
        self.timesteps = torch.from_numpy(steps)
        self._index = {int(t): i for i, t in enumerate(steps)}
        self._reset()
        return self.timesteps

    def _reset(self) -> None:
        """Clear per-run state (multistep history)."""

    def step_index(self, t: int) -> int:
        """Position of ``t`` in the current run's timesteps."""
        if self.timesteps is None:
            raise RuntimeError("call set_timesteps() before step()")
        t = int(t)
        if t not in self._index:
            raise InputError(f"timestep {t} is not one of this run's timesteps")
        return self._index[t]

    def previous_timestep(self, t: int) -> int:
        """The timestep a step from ``t`` lands on; -1 (clean data) after the last one."""
        i = self.step_index(t)
        return int(self.timesteps[i + 1]) if i + 1 < self.num_inference_steps else -1

    def step(
        self,
        model_output: torch.Tensor,
        t: int,
        x_t: torch.Tensor,
        generator: torch.Generator | None = None,
    ) -> StepOutput:
        raise NotImplementedError

    def _predict(self, model_output: torch.Tensor, t: int, x_t: torch.Tensor):
        check(
            model_output.shape == x_t.shape,
            f"model output shape {tuple(model_output.shape)} != sample shape {tuple(x_t.shape)}",
        )
        return model_predictions(model_output, x_t, int(t), self.schedule, self.prediction_type)


class DDPMSampler(Sampler):
    """Ancestral sampler of DDPM (Ho et al. 2020, algorithm 2), posterior variance beta_tilde.

    By default it visits all T timesteps. With fewer steps it samples the respaced process whose
    alpha_bar are those of the visited timesteps (Nichol & Dhariwal 2021, section 4):
    beta_t = 1 - alpha_bar_t / alpha_bar_{t_prev}, which is the usual beta_t when t_prev = t - 1.
    """

    def set_timesteps(
        self, num_inference_steps: int | None = None, max_timestep: int | None = None
    ) -> torch.Tensor:
        """As :meth:`Sampler.set_timesteps`; ``None`` means every step (the paper's sampler)."""
        if num_inference_steps is None:
            top = self.schedule.num_train_steps - 1 if max_timestep is None else max_timestep
            num_inference_steps = top + 1
        return super().set_timesteps(num_inference_steps, max_timestep)

    def step(self, model_output, t, x_t, generator=None) -> StepOutput:
        """One ancestral step x_t -> x_{t_prev} ~ q(x_{t_prev} | x_t, x0_hat).

        Args:
            model_output: network output at ``t`` (B, T, D).
            t: current timestep (one of ``self.timesteps``).
            x_t: current sample (B, T, D).
            generator: source of the step's noise.
        """
        s = self.schedule
        # 1. alpha_bar_t, alpha_bar_{t_prev} and this step's alpha_t, beta_t
        t_prev = self.previous_timestep(t)
        ab_t, ab_prev = s.alpha_bar_value(t), s.alpha_bar_value(t_prev)
        alpha_t = ab_t / ab_prev
        beta_t = 1.0 - alpha_t
        # 2. x0_hat and eps_hat from the network output
        pred = self._predict(model_output, t, x_t)
        # 3. posterior mean mu_tilde(x_t, x0_hat), Ho et al. formula (7)
        coef_x0 = math.sqrt(ab_prev) * beta_t / (1.0 - ab_t)
        coef_xt = math.sqrt(alpha_t) * (1.0 - ab_prev) / (1.0 - ab_t)
        mean = coef_x0 * pred.pred_x0 + coef_xt * x_t
        # 4. add noise of variance beta_tilde_t = (1 - ab_prev) / (1 - ab_t) beta_t, none at the end
        if t_prev < 0:
            return StepOutput(prev_sample=mean, pred_x0=pred.pred_x0)
        var = (1.0 - ab_prev) / (1.0 - ab_t) * beta_t
        prev = mean + math.sqrt(var) * standard_normal(x_t, generator)
        return StepOutput(prev_sample=prev, pred_x0=pred.pred_x0)


class DDIMSampler(Sampler):
    """DDIM (Song, Meng, Ermon 2021): deterministic for eta = 0, DDPM-like for eta = 1.

    Any number of steps; "trailing" spacing by default (see the module docstring).
    """

    def __init__(
        self,
        schedule: NoiseSchedule,
        prediction_type: str = "eps",
        eta: float = 0.0,
        timestep_spacing: str = "trailing",
    ):
        super().__init__(schedule, prediction_type, timestep_spacing)
        check(math.isfinite(eta) and eta >= 0.0, f"DDIM eta must be a number >= 0, got {eta}")
        self.eta = float(eta)

    def step(self, model_output, t, x_t, generator=None) -> StepOutput:
        """One DDIM step x_t -> x_{t_prev} (Song et al. formula (12)).

        Args:
            model_output: network output at ``t`` (B, T, D).
            t: current timestep (one of ``self.timesteps``).
            x_t: current sample (B, T, D).
            generator: source of the noise when eta > 0.
        """
        s = self.schedule
        # 1. t_prev and alpha_bar_t, alpha_bar_{t_prev} (the paper's alpha_t, alpha_{t-1})
        t_prev = self.previous_timestep(t)
        ab_t, ab_prev = s.alpha_bar_value(t), s.alpha_bar_value(t_prev)
        # 2. "predicted x0" and eps_theta(x_t) of formula (12)
        pred = self._predict(model_output, t, x_t)
        # 3. sigma_t(eta), formula (16); zero at the last step since ab_prev = 1
        sigma = self.eta * math.sqrt((1.0 - ab_prev) / (1.0 - ab_t) * (1.0 - ab_t / ab_prev))
        # 4. "direction pointing to x_t" of formula (12)
        direction = math.sqrt(max(1.0 - ab_prev - sigma**2, 0.0)) * pred.pred_noise
        # 5. x_{t-1} = sqrt(alpha_{t-1}) x0_hat + direction + sigma_t eps_t, formula (12)
        prev = math.sqrt(ab_prev) * pred.pred_x0 + direction
        if sigma > 0.0:
            prev = prev + sigma * standard_normal(x_t, generator)
        return StepOutput(prev_sample=prev, pred_x0=pred.pred_x0)


class DPMSolverPPSampler(Sampler):
    """DPM-Solver++(2M) of Lu et al. 2022 (algorithm 2), data-prediction multistep solver.

    With alpha_t = sqrt(alpha_bar_t), sigma_t = sqrt(1 - alpha_bar_t),
    lambda_t = log(alpha_t / sigma_t) and h_i = lambda_{t_i} - lambda_{t_{i-1}}:
        first order (i = 0, or order = 1):  x_{t_i} = sigma_{t_i} / sigma_{t_{i-1}} x_{t_{i-1}}
                                                      - alpha_{t_i} (e^{-h_i} - 1) x0_{i-1}
        second order:  the same with D_i = (1 + 1 / (2 r_i)) x0_{i-1} - 1 / (2 r_i) x0_{i-2},
                       r_i = h_{i-1} / h_i.
    The final step lands on sigma = 0 (lambda = inf), where the second-order correction is
    undefined, so it is always first order and returns the last x0 estimate exactly ("lower order
    final"); this is what keeps 5-10 step runs stable.

    The x0 history is per run: :meth:`set_timesteps` clears it, and it is keyed by step index, so
    re-running a step (RePaint resampling) overwrites rather than corrupts it.
    """

    def __init__(
        self,
        schedule: NoiseSchedule,
        prediction_type: str = "eps",
        order: int = 2,
        timestep_spacing: str = "trailing",
    ):
        super().__init__(schedule, prediction_type, timestep_spacing)
        check(order in (1, 2), f"DPM-Solver++ order must be 1 or 2, got {order}")
        self.order = order
        self._x0_history: dict[int, torch.Tensor] = {}

    def _reset(self) -> None:
        self._x0_history = {}

    def _lambda(self, t: int) -> float:
        ab = self.schedule.alpha_bar_value(t)
        return 0.5 * (math.log(ab) - math.log1p(-ab))

    def step(self, model_output, t, x_t, generator=None) -> StepOutput:
        """One multistep update x_{t_{i-1}} -> x_{t_i} (deterministic; ``generator`` unused).

        Args:
            model_output: network output at ``t`` (B, T, D).
            t: current timestep (one of ``self.timesteps``); steps must run in order.
            x_t: current sample (B, T, D).
        """
        s = self.schedule
        # 1. data prediction x0_theta(x_t, t), stored for the next step's correction
        i = self.step_index(t)
        pred = self._predict(model_output, t, x_t)
        self._x0_history[i] = pred.pred_x0
        # 2. final step to sigma = 0: the first-order update reduces to x0_theta exactly
        t_prev = self.previous_timestep(t)
        if t_prev < 0:
            return StepOutput(prev_sample=pred.pred_x0, pred_x0=pred.pred_x0)
        # 3. alpha, sigma, lambda at both ends and the step size h
        ab_s, ab_n = s.alpha_bar_value(t), s.alpha_bar_value(t_prev)
        alpha_n, sigma_s, sigma_n = math.sqrt(ab_n), math.sqrt(1.0 - ab_s), math.sqrt(1.0 - ab_n)
        lam_s, lam_n = self._lambda(t), self._lambda(t_prev)
        h = lam_n - lam_s
        # 4. D: x0 estimate, second-order corrected by the previous step's estimate
        d = pred.pred_x0
        if self.order == 2 and i >= 1 and (i - 1) in self._x0_history:
            h_last = lam_s - self._lambda(int(self.timesteps[i - 1]))
            r = h_last / h
            d = (1.0 + 0.5 / r) * pred.pred_x0 - (0.5 / r) * self._x0_history[i - 1]
        # 5. x_{t_i} = sigma_{t_i} / sigma_{t_{i-1}} x_{t_{i-1}} - alpha_{t_i} (e^{-h} - 1) D
        prev = (sigma_n / sigma_s) * x_t - alpha_n * math.expm1(-h) * d
        return StepOutput(prev_sample=prev, pred_x0=pred.pred_x0)


_SAMPLERS = {
    "ddpm": DDPMSampler,
    "ddim": DDIMSampler,
    "dpmpp": DPMSolverPPSampler,
}
_ALIASES = {"dpm-solver++": "dpmpp", "dpmsolver++": "dpmpp", "dpm++": "dpmpp", "dpmpp2m": "dpmpp"}
SAMPLER_NAMES = tuple(_SAMPLERS)


def sampler_key(name: str) -> str:
    """The registry key of sampler ``name`` (case-insensitive, aliases resolved); else a
    one-line InputError, with the closest name when one is close."""
    import difflib

    key = str(name).strip().lower()
    key = _ALIASES.get(key, key)
    if key not in _SAMPLERS:
        hint = difflib.get_close_matches(key, SAMPLER_NAMES, n=1)
        extra = f" (did you mean {hint[0]!r}?)" if hint else ""
        raise InputError(
            f"sampler {name!r} is unknown{extra}; choose one of {', '.join(SAMPLER_NAMES)}"
        )
    return key


def make_sampler(name: str, schedule: NoiseSchedule, prediction_type: str = "eps", **kwargs):
    """Build a sampler by name.

    Args:
        name: "ddpm", "ddim" or "dpmpp" (also "dpm-solver++", "dpmsolver++", "dpm++"),
            case-insensitive.
        schedule: the forward process the model was trained with.
        prediction_type: what the network predicts ("eps", "x0" or "v").
        **kwargs: sampler options (``eta`` for DDIM, ``order`` for DPM-Solver++,
            ``timestep_spacing`` for all).

    Returns:
        A :class:`Sampler`; call ``set_timesteps`` before stepping.
    """
    return _SAMPLERS[sampler_key(name)](schedule, prediction_type, **kwargs)
