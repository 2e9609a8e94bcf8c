"""Dispersions of a Monte Carlo case: the truth plant's atmosphere, aerodynamics and start.

Each case draws its own numbers from a generator seeded by ``(seed, case)``
(:func:`case_rng`), so a case's dispersions depend on the case number only,
never on which worker runs it or in which order.

Drawn per case (every spread a 1-σ standard deviation of a normal law):

- density scale ``k``: the truth density is ``k ρ`` (mean ``density_scale``);
- temperature offset ``ΔT`` [R]: the truth temperature is ``T + ΔT`` (the
  density stays ``k ρ``, so the pressure is ``k p (T + ΔT)/T``);
- multiplicative errors on the truth lift, drag and moment, ``1 + ε``;
- initial-state errors in altitude [ft], velocity [ft/s], flight-path angle
  and α [rad] (θ moves by both angle errors, as γ = θ − α);
- a constant vertical wind [ft/s], positive up (mean ``wind_fps``).

A negative spread is not an error of the whole run: :func:`draw` raises
:class:`~hvtfc.errors.InputError` inside the case, and the Monte Carlo
records it as that case's error.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

from hvtfc.errors import InputError

#: the spreads, in the order they are drawn (the order is part of the results)
SPREADS = ("density_sigma", "temperature_sigma_R", "lift_sigma", "drag_sigma", "moment_sigma",
           "altitude_sigma_ft", "velocity_sigma_fps", "gamma_sigma_rad", "alpha_sigma_rad",
           "wind_sigma_fps")


@dataclass(frozen=True)
class DispersionSpec:
    """Means and 1-σ spreads of the dispersions (the config's ``closed_loop.dispersions``)."""

    density_scale: float = 1.0
    density_sigma: float = 0.0
    temperature_offset_R: float = 0.0
    temperature_sigma_R: float = 0.0
    lift_sigma: float = 0.0
    drag_sigma: float = 0.0
    moment_sigma: float = 0.0
    altitude_sigma_ft: float = 0.0
    velocity_sigma_fps: float = 0.0
    gamma_sigma_rad: float = 0.0
    alpha_sigma_rad: float = 0.0
    wind_fps: float = 0.0
    wind_sigma_fps: float = 0.0

    @classmethod
    def from_config(cls, section) -> DispersionSpec:
        """From any object with these attribute names (a config section).

        Args:
            section: ``closed_loop.dispersions`` (spreads in their fields' units: [R], [ft], [ft/s], [rad]).
        """
        return cls(**{f.name: float(getattr(section, f.name)) for f in fields(cls)})


@dataclass(frozen=True)
class CaseDispersion:
    """The numbers one case flies with (truth plant only; the guidance does not know them)."""

    density_scale: float = 1.0
    temperature_offset_R: float = 0.0
    lift_factor: float = 1.0
    drag_factor: float = 1.0
    moment_factor: float = 1.0
    altitude_ft: float = 0.0
    velocity_fps: float = 0.0
    gamma_rad: float = 0.0
    alpha_rad: float = 0.0
    wind_fps: float = 0.0

    def as_dict(self) -> dict[str, float]:
        return {f.name: float(getattr(self, f.name)) for f in fields(self)}

    def perturb_start(self, x0: np.ndarray) -> np.ndarray:
        """The start state (x, z, θ, α, v[, Q]) moved by the initial-state errors.

        Args:
            x0: the nominal start state ``(5,)`` or ``(6,)`` [ft, ft, rad, rad, ft/s(, rad/s)].
        """
        x = np.array(x0, dtype=float)
        x[1] += self.altitude_ft
        x[2] += self.gamma_rad + self.alpha_rad
        x[3] += self.alpha_rad
        x[4] += self.velocity_fps
        return x


NOMINAL = CaseDispersion()


def case_rng(seed: int, case: int) -> np.random.Generator:
    """The generator of case ``case``: seeded by the pair, independent of every other case.

    Args:
        seed: the Monte Carlo's seed, >= 0.
        case: the case number, >= 0.
    """
    if case < 0 or seed < 0:
        raise InputError(f"seed and case number must be >= 0, got seed {seed}, case {case}")
    return np.random.default_rng(np.random.SeedSequence([int(seed), int(case)]))


def draw(spec: DispersionSpec, seed: int, case: int) -> CaseDispersion:
    """Case ``case``'s dispersions.

    Args:
        spec: the means and 1-σ spreads.
        seed: the Monte Carlo's seed, >= 0.
        case: the case number, >= 0.

    Raises:
        InputError: a negative spread, or a density scale that is not positive.
    """
    for name in SPREADS:
        v = getattr(spec, name)
        if not np.isfinite(v) or v < 0.0:
            raise InputError(f"dispersion {name} = {v!r} is invalid; a standard deviation must be >= 0")
    e = case_rng(seed, case).standard_normal(len(SPREADS))
    s = {name: getattr(spec, name) * e[i] for i, name in enumerate(SPREADS)}
    k = spec.density_scale + s["density_sigma"]
    if not k > 0.0:
        raise InputError(f"dispersion: drawn density scale {k:.6g} is not positive")
    return CaseDispersion(
        density_scale=float(k), temperature_offset_R=float(spec.temperature_offset_R + s["temperature_sigma_R"]),
        lift_factor=float(1.0 + s["lift_sigma"]), drag_factor=float(1.0 + s["drag_sigma"]),
        moment_factor=float(1.0 + s["moment_sigma"]), altitude_ft=float(s["altitude_sigma_ft"]),
        velocity_fps=float(s["velocity_sigma_fps"]), gamma_rad=float(s["gamma_sigma_rad"]),
        alpha_rad=float(s["alpha_sigma_rad"]), wind_fps=float(spec.wind_fps + s["wind_sigma_fps"]),
    )
