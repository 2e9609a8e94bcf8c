"""hvtfc: fast optimal control of a hypersonic vehicle.

Panel-method aerodynamics (oblique shocks and Prandtl-Meyer expansions),
Theory of Functional Connections and lookup-table surrogates, trajectory
simulation and a primal-dual interior-point DDP solver (DPIP).

All APIs use radians and English units (ft, s, slug, lbf, psf, Rankine).
"""

__version__ = "0.1.0"
