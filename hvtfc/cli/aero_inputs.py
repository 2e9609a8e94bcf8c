"""Conditions for ``hvtfc aero``: from the options or an ``--input`` table, checked.

Input columns (``--input FILE``, CSV or HDF5), each with the aliases under
which hvtfc's own outputs write it, so a file hvtfc wrote can be fed back:

==============  ==========================  ==============================================
input           column names                written by
==============  ==========================  ==============================================
altitude [ft]   altitude_ft, altitude, z    ``aero`` (altitude_ft), ``simulate`` (z)
Mach [-]        mach                        ``aero``, ``simulate``
speed [ft/s]    velocity_fps, velocity, v   ``simulate`` (v)
α [rad]         alpha                       ``aero``, ``simulate``
δe [rad]        elevon, trimmed_elevon      ``aero``, ``simulate`` (full-state: elevon;
                                            zero-moment: trimmed_elevon)
==============  ==========================  ==============================================

A column may name its unit as hvtfc writes it (a CSV header ``z [ft]``, an
HDF5 ``units`` attribute); a unit other than the one above is an error.
Exactly one speed is needed (Mach or velocity); altitude defaults to sea level
only when the file has no altitude column at all. Two columns that give the
same input (``mach`` beside ``v`` as ``simulate`` writes them, ``elevon``
beside ``trimmed_elevon`` as ``aero --trimmed`` writes them) must agree (relative
1e-6), else the file is rejected naming both. Result columns that hvtfc
writes (pressures, forces, ``t_max``, ``t``, ``x``, ``theta``, ``q``,
``extrapolated``) are accepted and ignored; any other column is an error
listing the accepted names.

Limits every method shares (errors): 1 < M ≤ :data:`MACH_MAX`, velocity > 0,
|α|, |δe| ≤ :data:`ANGLE_MAX` rad (a value above 1 gets the hint that angles
are radians), altitude inside the atmosphere's range. The narrower validated
domain (config ``[domains]``) is checked after evaluation by
:func:`outside_domain`.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from hvtfc._checks import as_finite_array
from hvtfc.cli.common import info
from hvtfc.errors import DomainError, InputError
from hvtfc.io import read_columns_with_units

#: Highest Mach number any method accepts (the perfect-gas panel model's range; config domains.mach ≤ 50).
MACH_MAX = 50.0
#: Largest |α| and |δe| [rad] any method accepts (below π/2, where the panel geometry folds over).
ANGLE_MAX = 1.5

#: input -> column names accepted for it (canonical first).
INPUT_COLUMNS = {
    "altitude_ft": ("altitude_ft", "altitude", "z"),
    "mach": ("mach",),
    "velocity_fps": ("velocity_fps", "velocity", "v"),
    "alpha": ("alpha",),
    "elevon": ("elevon", "trimmed_elevon"),
}
PRESSURES = ("p_upper", "p_lower", "p_nacelle", "p_aft", "p_elevon_upper", "p_elevon_lower")
#: result columns hvtfc writes (aero, simulate): accepted in an --input file and ignored.
RESULT_COLUMNS = (*PRESSURES, "t_max", "lift", "drag", "moment", "extrapolated", "t", "x", "theta", "q")
#: input -> the units its column may name (a CSV header's ``z [ft]``, an HDF5 ``units`` attribute).
INPUT_UNITS = {"altitude_ft": ("ft",), "mach": ("1", "-", ""), "velocity_fps": ("ft/s",),
               "alpha": ("rad",), "elevon": ("rad",)}


def accepted_names() -> str:
    """The accepted column names, for error messages (one line)."""
    groups = [" or ".join(names) for names in INPUT_COLUMNS.values()]
    return f"accepted: {', '.join(groups)}; ignored results: {', '.join(RESULT_COLUMNS)}"


@dataclass
class Conditions:
    """One entry per row: altitude [ft], Mach or velocity [ft/s] (one is None), α, δe [rad] or None."""

    altitude_ft: np.ndarray
    mach: np.ndarray | None
    velocity_fps: np.ndarray | None
    alpha: np.ndarray
    elevon: np.ndarray | None


def _merge(path: Path, cols: dict, key: str) -> tuple[np.ndarray | None, str | None]:
    """The column(s) giving input ``key``: (values, name used); alias columns must agree."""
    present = [c for c in INPUT_COLUMNS[key] if c in cols]
    if not present:
        return None, None
    first = cols[present[0]]
    for other in present[1:]:
        _agree(path, present[0], first, other, cols[other])
    return first, present[0]


def _agree(path, name_a, a, name_b, b, what=""):
    bad = ~np.isclose(a, b, rtol=1e-6, atol=1e-12)
    if bad.any():
        i = int(np.argmax(bad))
        raise InputError(
            f"input file {path} has conflicting columns '{name_a}' and '{name_b}'{what}: "
            f"row {i + 1} has {a[i]:g} and {b[i]:g}; give one of them"
        )


def _check_units(path: Path, units: dict[str, str | None]) -> None:
    """An input column that names its unit must name the one hvtfc reads it in (ft, ft/s, rad, 1)."""
    for key, names in INPUT_COLUMNS.items():
        for name in names:
            unit = units.get(name)
            if unit is not None and unit not in INPUT_UNITS[key]:
                raise InputError(f"input file {path} column '{name}' is in {unit!r}; hvtfc reads it in "
                                 f"{INPUT_UNITS[key][0]!r} (convert it, or drop the unit)")


def from_file(path: Path, trimmed: bool, atmosphere) -> Conditions:
    """Conditions from an ``--input`` table (see the module docstring for the columns).

    Args:
        path: the CSV or HDF5 table.
        trimmed: trimmed conditions (elevon solved for zero moment), without an elevon column.
        atmosphere: the :class:`~hvtfc.physics.atmosphere.Atmosphere` (Mach from velocity).
    """
    cols, units = read_columns_with_units(path)
    _check_units(path, units)
    known = {c for names in INPUT_COLUMNS.values() for c in names} | set(RESULT_COLUMNS)
    unknown = [c for c in cols if c not in known]
    if unknown:
        raise InputError(
            f"input file {path} has unknown column(s) {', '.join(map(repr, unknown))}; {accepted_names()}"
        )
    got = {k: _merge(path, cols, k) for k in INPUT_COLUMNS}
    missing = [k for k in (("alpha",) if trimmed else ("alpha", "elevon")) if got[k][0] is None]
    if got["mach"][0] is None and got["velocity_fps"][0] is None:
        missing.append("mach or velocity_fps")
    if missing:
        raise InputError(
            f"input file {path} lacks column(s) {', '.join(missing)}; has {', '.join(cols)}; "
            f"{accepted_names()}"
        )
    z, _ = got["altitude_ft"]
    n = len(got["alpha"][0])
    z = np.zeros(n) if z is None else as_finite_array(z, got["altitude_ft"][1])
    (mach, mname), (vel, vname) = got["mach"], got["velocity_fps"]
    if mach is not None and vel is not None:  # both: they must describe one speed
        derived = as_finite_array(vel, vname) / atmosphere.speed_of_sound(z)
        _agree(path, mname, as_finite_array(mach, mname), vname, derived, " (as Mach)")
        vel = None
    if trimmed and got["elevon"][0] is not None:
        info(f"note: --trimmed computes the elevon; the file's '{got['elevon'][1]}' column is not used")
    return Conditions(z, mach, vel, got["alpha"][0], None if trimmed else got["elevon"][0])


def _angle_error(name: str, values: np.ndarray) -> None:
    bad = np.abs(values) > ANGLE_MAX
    if bad.any():
        i = int(np.argmax(bad))
        raise DomainError(
            f"{name} = {values[i]:g} rad at index {i} is outside the allowed range "
            f"[{-ANGLE_MAX:g}, {ANGLE_MAX:g}] rad; angles are radians "
            f"({values[i]:g}° would be {np.radians(values[i]):.4g} rad)"
        )


def checked_mach(cond: Conditions, atmosphere) -> np.ndarray:
    """Mach of every row, after the limits every method shares (errors, see the module docstring).

    Args:
        cond: the conditions.
        atmosphere: the :class:`~hvtfc.physics.atmosphere.Atmosphere`.
    """
    z = as_finite_array(cond.altitude_ft, "altitude_ft")
    alpha = as_finite_array(cond.alpha, "alpha")
    _angle_error("alpha", alpha)
    if cond.elevon is not None:
        _angle_error("elevon", as_finite_array(cond.elevon, "elevon"))
    if cond.mach is not None:
        mach = as_finite_array(cond.mach, "mach")
        atmosphere.ratios(z)  # the altitude range, before the Mach range
        name = "mach"
    else:
        v = as_finite_array(cond.velocity_fps, "velocity_fps")
        if (v <= 0).any():
            i = int(np.argmax(v <= 0))
            raise DomainError(f"velocity_fps = {v[i]:g} ft/s at index {i} must be positive")
        mach = v / atmosphere.speed_of_sound(z)  # (no dynamic pressure: v² may overflow)
        name = "mach (from velocity_fps)"
    low, high = mach <= 1.0, mach > MACH_MAX
    if low.any():
        i = int(np.argmax(low))
        raise DomainError(f"{name} = {mach[i]:g} at index {i} is not supersonic; the model needs "
                          f"1 < M ≤ {MACH_MAX:g}")
    if high.any():
        i = int(np.argmax(high))
        raise DomainError(f"{name} = {mach[i]:.4g} at index {i} is outside the allowed range "
                          f"1 < M ≤ {MACH_MAX:g}")
    return mach


def outside_domain(cfg, trimmed: bool, z, mach, alpha, elevon) -> tuple[np.ndarray, list[str]]:
    """Rows outside the validated domain (config ``[domains]``): (mask, one phrase per input).

    For the direct model these rows are extrapolations: evaluated, flagged
    and warned about. Angles above 1 rad in magnitude get the hint that
    angles are radians.

    Args:
        cfg: the loaded config.
        trimmed: trimmed conditions (no elevon).
        z: altitudes [ft].
        mach: Mach numbers [-].
        alpha: angles of attack [rad].
        elevon: elevon deflections [rad] (ignored when trimmed).
    """
    d = cfg.domains
    checks = [("altitude_ft", z, d.altitude, "ft"), ("mach", mach, d.mach, ""),
              ("alpha", alpha, d.trimmed_alpha if trimmed else d.alpha, "rad")]
    if elevon is not None:
        checks.append(("elevon", elevon, d.elevon, "rad"))
    mask = np.zeros(np.shape(mach), dtype=bool)
    phrases = []
    for name, x, (lo, hi), unit in checks:
        bad = (x < lo) | (x > hi)
        if not bad.any():
            continue
        mask |= bad
        i = int(np.argmax(bad))
        u = f" {unit}" if unit else ""
        hint = "; angles are radians" if unit == "rad" and np.abs(x[bad]).max() > 1 else ""
        phrases.append(f"{name} = {x[i]:g}{u} (row {i}, {int(bad.sum())} in all) outside "
                       f"[{lo:g}, {hi:g}]{u}{hint}")
    return mask, phrases
