"""Single-point kernels: one condition at a time, in float arithmetic.

The library's public functions are vectorised (arrays in, arrays out) and pay
tens of numpy calls whatever the size. Single trajectories and the solver's
rollouts evaluate one state at a time, so they call the kernels of this
package explicitly instead:

- :mod:`~hvtfc.kernels.atmosphere`: the US 1976 ratios and the freestream at one altitude;
- :mod:`~hvtfc.kernels.gasdynamics`: one oblique shock or Prandtl-Meyer turn;
- :mod:`~hvtfc.kernels.panel`: the panel method and trim at one condition;
- :mod:`~hvtfc.kernels.tfc`: Legendre rows and the ξ contraction at one point;
- :mod:`~hvtfc.kernels.tfc_aero`: the Mach TFC aero model at one condition, with its partials;
- :mod:`~hvtfc.kernels.lookup`: lookup-table interpolation at one point;
- :mod:`~hvtfc.kernels.dynamics`: point-mass rates and one RK4 step;
- :mod:`~hvtfc.kernels.second_order`: exact second partials of the zero-moment RK4 step;
- :mod:`~hvtfc.kernels.constraints`: OCP 2's zone and trimmed-domain rows on the next state;
- :mod:`~hvtfc.kernels.trajectory`, :mod:`~hvtfc.kernels.ocp`, :mod:`~hvtfc.kernels.riccati`:
  whole trajectories, the solver's rollouts and batches, and its backward recursion;
- :mod:`~hvtfc.kernels.plant`: the closed loop's dispersed truth plant over one node interval.

Each kernel gives its array path's numbers (held to it by
``tests/kernels/test_kernels.py``). A kernel never decides an unusual case:
when an input is outside its domain, not finite, or anything else needs the
array path's judgement (a detached shock, an untrimmable condition), it
raises :class:`KernelFallback` and the caller redoes that point with the
array path, which returns or raises exactly what it always does.

Kernels import only the foundation and :mod:`hvtfc.physics` (for constants),
so every layer above may call them.
"""


class KernelFallback(Exception):
    """A single-point kernel met a case it leaves to the array path (the one fallback signal)."""


__all__ = ["KernelFallback"]
