"""The inequality rows of the thesis's OCPs: their scaling, names and units.

DPIP sees every constraint scaled to order one (ft by 10⁴, rad by 0.1, R by
10; Mach and the elevon as they are), because the interior point starts its
slacks at 1. Each row has a name (the solution tables' limit-column names:
``alpha_max``, ``no_fly_zone1_z_min``, ``t_max_max``), the unit of the
constrained quantity and its scale (:class:`IneqRow`), so the solve-ocp
artifact stores the duals and violations per row in that row's own unit.
:data:`INEQ_NAMES` are the labels the solver's messages use.
"""

from __future__ import annotations

from dataclasses import dataclass

from hvtfc.thesis.flyable import SCALE_RATE
from hvtfc.thesis.zones import zones_from_config

SCALE_FT = 1.0e4  # no-fly constraints [ft] -> O(1)
SCALE_RAD = 0.1  # alpha constraints [rad] -> O(1)
SCALE_MACH = 1.0
SCALE_R = 10.0  # temperature constraint [R] -> O(1)
INACTIVE = -1.0  # value of a switched-off constraint (DPIP convention)


@dataclass(frozen=True)
class IneqRow:
    """One inequality row of a thesis problem, as the artifact names it.

    Attributes:
        name: the constraint and side, in the solution tables' limit-column names
            (``alpha_max``, ``no_fly_zone1_z_min``, ``t_max_max``); a row at the
            ``j``-th between-node point of each interval ends in ``_between{j}``.
        unit: the unit of the constrained quantity (``ft``, ``rad``, ``1``, ``R``, ``rad/s``).
        scale: that unit per solver unit: the row's value ``g`` times ``scale`` is
            the excess over the limit in ``unit`` (ft by 10⁴, rad by 0.1, R by 10).
    """

    name: str
    unit: str
    scale: float


ELEVON_ROWS = (IneqRow("elevon_max", "rad", 1.0), IneqRow("elevon_min", "rad", 1.0))
ALPHA_ROWS = (IneqRow("alpha_max", "rad", SCALE_RAD), IneqRow("alpha_min", "rad", SCALE_RAD))
TRIM_DOMAIN_ROWS = (*ALPHA_ROWS, IneqRow("mach_max", "1", SCALE_MACH), IneqRow("mach_min", "1", SCALE_MACH))
TEMPERATURE_ROWS = (IneqRow("t_max_max", "R", SCALE_R),)
RATE_ROWS = (IneqRow("elevon_rate_max", "rad/s", SCALE_RATE), IneqRow("elevon_rate_min", "rad/s", SCALE_RATE))


def zone_rows(cfg) -> tuple[IneqRow, ...]:
    """The no-fly zones' rows: ``no_fly_zone<i>_z_min`` (a floor) or ``_z_max`` (a ceiling), in ft.

    Args:
        cfg: the loaded config (its zones).
    """
    return tuple(IneqRow(f"no_fly_zone{i + 1}_z_{'min' if zone.side == 'floor' else 'max'}", "ft", SCALE_FT)
                 for i, zone in enumerate(zones_from_config(cfg)))


def between_rows(rows: tuple[IneqRow, ...], sampler) -> tuple[IneqRow, ...]:
    """The rows of a node constraint at the between-node points, point by point (as they are stacked).

    Args:
        rows: the node constraint's rows.
        sampler: the problem's :class:`~hvtfc.thesis.flyable.Sampler` (None: no between-node points).
    """
    if sampler is None or sampler.size == 0:
        return ()
    return tuple(IneqRow(f"{r.name}_between{j}", r.unit, r.scale) for j in range(1, sampler.size + 1) for r in rows)


_DOMAIN_ROWS = ("alpha <= max [0.1 rad]", "alpha >= min [0.1 rad]", "Mach <= max", "Mach >= min")
#: Per problem: the labels of its inequality rows, in the scaled units the solver sees (messages only).
INEQ_NAMES = {
    1: ("elevon <= max [rad]", "elevon >= min [rad]", "alpha <= max [0.1 rad]", "alpha >= min [0.1 rad]"),
    2: ("no-fly zone 1: z above its floor [1e4 ft]", "no-fly zone 2: z below its ceiling [1e4 ft]", *_DOMAIN_ROWS),
    3: ("T_max <= T_limit [10 R]", *_DOMAIN_ROWS),
}
