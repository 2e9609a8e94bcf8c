"""The one aerodynamics interface: direct panel method, lookup tables, TFC.

Dynamics, simulation and the optimal control problems call only the two
methods of :class:`AeroModel`:

- ``full(altitude_ft, velocity_fps, alpha, elevon, derivatives=False)``:
  lift [lbf/ft], drag [lbf/ft], moment [ft·lbf/ft] and T_max [R] at the real
  altitude, for the full-state model;
- ``trimmed(altitude_ft, velocity_fps, alpha, derivatives=False)``: trimmed
  lift and drag [lbf/ft], δe_trim [rad] and T_max [R], for the zero-moment
  model.

With ``derivatives=True`` the result also carries ``jac``: for every output
its partials with respect to the inputs in order, stacked on a leading axis
(``(4, *shape)`` for ``full``: altitude, velocity, alpha, elevon; ``(3,
*shape)`` for ``trimmed``). The direct model gets them by central finite
differences of the vectorised panel method, evaluated for all points in one
call; the TFC models analytically. A custom model whose ``_full`` or
``_trimmed`` returns no ``jac`` (or leaves outputs out of it) gets the missing
partials by central finite differences of its own values (one stacked call,
steps :attr:`AeroModel.fd_steps`), so any model that returns values works with
the dynamics and the optimal control problems.

Every model carries its validity box (:class:`Validity`, from
:meth:`AeroModel.validity`), so callers never need to know which model they
hold; and its single-point path (``point_full``, ``point_trimmed``) for
single trajectories and solver rollouts, which models with a kernel in
:mod:`hvtfc.kernels` override.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from hvtfc._checks import as_finite_array, broadcast
from hvtfc.errors import InputError
from hvtfc.physics.atmosphere import Atmosphere
from hvtfc.physics.vehicle import Vehicle

FULL_OUTPUTS = ("lift", "drag", "moment", "t_max")
TRIMMED_OUTPUTS = ("lift", "drag", "elevon", "t_max")
FULL_INPUTS = ("altitude", "velocity", "alpha", "elevon")
TRIMMED_INPUTS = ("altitude", "velocity", "alpha")


@dataclass(frozen=True)
class AeroResult:
    """Aerodynamic outputs at an array of conditions.

    Attributes:
        values: output name -> array (lift, drag [lbf/ft], moment [ft·lbf/ft],
            elevon [rad], t_max [R]).
        mach: freestream Mach number of each condition.
        jac: output name -> partials stacked on a leading input axis (empty
            unless derivatives were asked for).
    """

    values: dict[str, np.ndarray]
    mach: np.ndarray
    jac: dict[str, np.ndarray] = field(default_factory=dict)

    def __getitem__(self, key: str) -> np.ndarray:
        return self.values[key]


def _same_float_arrays(*arrays) -> bool:
    """True when every argument is a finite float64 ndarray of one shape (no conversion needed)."""
    first = arrays[0]
    if not isinstance(first, np.ndarray) or first.dtype != np.float64:
        return False
    for a in arrays[1:]:
        if not isinstance(a, np.ndarray) or a.dtype != np.float64 or a.shape != first.shape:
            return False
    return all(np.isfinite(a).all() for a in arrays)


Interval = tuple[float, float]


@dataclass(frozen=True)
class Validity:
    """Where a model may be evaluated: a closed interval per input, or None for no limit.

    Attributes:
        altitude: geometric altitude [ft].
        velocity: speed [ft/s].
        mach: freestream Mach number [-].
        alpha: angle of attack [rad].
        elevon: elevon deflection [rad] (None for the zero-moment model, whose elevon is an output).
    """

    altitude: Interval | None = None
    velocity: Interval | None = None
    mach: Interval | None = None
    alpha: Interval | None = None
    elevon: Interval | None = None


def _interval(bounds) -> Interval:
    return (float(bounds[0]), float(bounds[1]))


class AeroModel:
    """Base of every aerodynamic model; subclasses implement ``_full`` and ``_trimmed``.

    Attributes:
        name: the method's name in :data:`hvtfc.aero.registry.METHODS`, for labels only.
        derivatives: ``"analytic"`` or ``"finite-difference"``: how ``jac`` is obtained.
        vehicle, atmosphere: the model objects the outputs refer to.
    """

    name = "abstract"
    derivatives = "finite-difference"
    #: central-difference steps per input: altitude [ft], velocity [ft/s], alpha, elevon [rad].
    #: Small against the model's scales (the 20,000 ft scale height, the Mach
    #: range), large against the trim solve's 1e-13 rad tolerance.
    fd_steps = (1.0, 0.01, 1e-6, 1e-6)

    def __init__(self, vehicle: Vehicle, atmosphere: Atmosphere):
        self.vehicle = vehicle
        self.atmosphere = atmosphere

    def validity(self, trimmed: bool = False) -> Validity:
        """The box the full (or, with ``trimmed``, the zero-moment) model is valid in.

        The base class limits only the altitude, to the atmosphere's range;
        surrogates add the domains they were fitted or tabulated on.
        """
        return Validity(altitude=(self.atmosphere.z_min_ft, self.atmosphere.z_max_ft))

    # -- subclasses ------------------------------------------------------------
    def _full(self, z, v, alpha, elevon, derivatives: bool) -> AeroResult:
        raise NotImplementedError

    def _trimmed(self, z, v, alpha, derivatives: bool) -> AeroResult:
        raise NotImplementedError

    # -- public ----------------------------------------------------------------
    def full(self, altitude_ft, velocity_fps, alpha, elevon, derivatives: bool = False) -> AeroResult:
        """Lift, drag, moment and T_max at (altitude [ft], velocity [ft/s], α [rad], δe [rad]).

        Parameters
        ----------
        altitude_ft, velocity_fps, alpha, elevon:
            Altitude [ft], speed [ft/s], angle of attack [rad] and elevon
            deflection [rad]: scalars or arrays, broadcast together.
        derivatives:
            Also return the Jacobian of every output with respect to the four inputs.

        Returns
        -------
        AeroResult
            ``lift``, ``drag`` [lbf/ft], ``moment`` [ft lbf/ft], ``t_max`` [R] and ``mach``.
        """
        if _same_float_arrays(altitude_ft, velocity_fps, alpha, elevon):  # the trajectory hot path
            inputs = [altitude_ft, velocity_fps, alpha, elevon]
            return self._complete(self._full(*inputs, derivatives), "full", inputs, derivatives)
        z, v, a, e = broadcast(
            {
                "altitude_ft": as_finite_array(altitude_ft, "altitude_ft"),
                "velocity_fps": as_finite_array(velocity_fps, "velocity_fps"),
                "alpha": as_finite_array(alpha, "alpha"),
                "elevon": as_finite_array(elevon, "elevon"),
            }
        )
        return self._complete(self._full(z, v, a, e, derivatives), "full", [z, v, a, e], derivatives)

    def trimmed(self, altitude_ft, velocity_fps, alpha, derivatives: bool = False) -> AeroResult:
        """Trimmed lift, drag, δe_trim and T_max at (altitude [ft], velocity [ft/s], α [rad]).

        Parameters
        ----------
        altitude_ft, velocity_fps, alpha:
            Altitude [ft], speed [ft/s] and angle of attack [rad], broadcast together.
        derivatives:
            Also return the Jacobian of every output with respect to the three inputs.
        """
        if _same_float_arrays(altitude_ft, velocity_fps, alpha):  # the trajectory hot path
            inputs = [altitude_ft, velocity_fps, alpha]
            return self._complete(self._trimmed(*inputs, derivatives), "trimmed", inputs, derivatives)
        z, v, a = broadcast(
            {
                "altitude_ft": as_finite_array(altitude_ft, "altitude_ft"),
                "velocity_fps": as_finite_array(velocity_fps, "velocity_fps"),
                "alpha": as_finite_array(alpha, "alpha"),
            }
        )
        return self._complete(self._trimmed(z, v, a, derivatives), "trimmed", [z, v, a], derivatives)

    def _complete(self, result, kind: str, inputs: list, derivatives: bool) -> AeroResult:
        """Check what ``_full``/``_trimmed`` returned; fill partials it left out by finite differences.

        A one-line :class:`~hvtfc.errors.InputError` names the method and what it must
        return when the result is not an :class:`AeroResult` or lacks an output.
        """
        outputs = FULL_OUTPUTS if kind == "full" else TRIMMED_OUTPUTS
        where = f"{type(self).__name__}._{kind}"
        if not isinstance(result, AeroResult):
            raise InputError(f"{where} must return an AeroResult(values, mach, jac), got {type(result).__name__}")
        missing = [k for k in outputs if k not in result.values]
        if missing:
            raise InputError(f"{where} must return values for {', '.join(outputs)}; missing: {', '.join(missing)}")
        if not derivatives:
            return result
        jac = dict(result.jac or {})
        absent = [k for k in outputs if k not in jac]
        if absent:
            method = self._full if kind == "full" else self._trimmed
            jac.update(self._fd_jacobian(lambda *x: method(*x, False).values,
                                         [np.asarray(x, dtype=float) for x in inputs], absent))
        d = len(inputs)
        shape = np.shape(result.values[outputs[0]])
        for k in outputs:
            if np.shape(jac[k]) != (d, *shape):
                raise InputError(f"{where}: jac[{k!r}] must have shape {(d, *shape)} (one row per input "
                                 f"{', '.join(FULL_INPUTS[:d] if kind == 'full' else TRIMMED_INPUTS)}), "
                                 f"got {np.shape(jac[k])}")
        if absent:
            result = AeroResult(result.values, result.mach, jac)
        return result

    # -- one condition as floats (single trajectories, OCP rollouts) ----------
    def point_full(self, z: float, v: float, alpha: float, elevon: float) -> tuple[float, ...]:
        """(lift, drag, moment, T_max, Mach) at one condition, as floats (units of :meth:`full`).

        ``z`` [ft], ``v`` [ft/s], ``alpha`` [rad] and ``elevon`` [rad] are floats.

        Models with a scalar kernel override this; the default goes through
        :meth:`full` with one-element arrays. Raises what :meth:`full` raises.
        """
        a = self.full(np.array([z]), np.array([v]), np.array([alpha]), np.array([elevon]))
        return tuple(float(np.reshape(a[k], -1)[0]) for k in FULL_OUTPUTS) + (float(np.reshape(a.mach, -1)[0]),)

    def point_trimmed(self, z: float, v: float, alpha: float) -> tuple[float, ...]:
        """(lift, drag, δe_trim, T_max, Mach) at one condition, as floats (see :meth:`point_full`).

        ``z`` [ft], ``v`` [ft/s] and ``alpha`` [rad] are floats.
        """
        a = self.trimmed(np.array([z]), np.array([v]), np.array([alpha]))
        return tuple(float(np.reshape(a[k], -1)[0]) for k in TRIMMED_OUTPUTS) + (float(np.reshape(a.mach, -1)[0]),)

    # -- shared numerical differentiation -------------------------------------
    def _fd_bounds(self) -> list[tuple[float, float]]:
        """Per input (altitude, velocity, alpha, elevon) the interval the differences stay in."""
        atm = self.atmosphere
        return [(atm.z_min_ft, atm.z_max_ft)] + [(-np.inf, np.inf)] * 3

    def _fd_jacobian(self, func, inputs: list[np.ndarray], names, bounds=None) -> dict[str, np.ndarray]:
        """Central differences of ``func(*inputs) -> dict`` for all points in one call.

        All 2·d perturbed copies of the inputs are stacked on a new leading
        axis and evaluated together, so the panel method runs once. At the
        ends of ``bounds`` (default :meth:`_fd_bounds`: sea level, the top of
        the atmosphere) the difference is one-sided instead of stepping outside
        the domain.
        """
        d = len(inputs)
        stacked = [np.repeat(x[None], 2 * d, axis=0) for x in inputs]
        widths = []
        bounds = self._fd_bounds() if bounds is None else bounds
        for j, (h, (lo, hi)) in enumerate(zip(self.fd_steps[:d], bounds[:d])):
            if lo == -np.inf and hi == np.inf:
                stacked[j][2 * j] += h
                stacked[j][2 * j + 1] -= h
                widths.append(2 * h)
                continue
            up = np.minimum(inputs[j] + h, hi)
            dn = np.maximum(inputs[j] - h, lo)
            stacked[j][2 * j] = up
            stacked[j][2 * j + 1] = dn
            widths.append(up - dn)
        out = func(*stacked)
        jac = {}
        for name in names:
            vals = out[name]
            jac[name] = np.stack(
                [(vals[2 * j] - vals[2 * j + 1]) / widths[j] for j in range(d)]
            )
        return jac
