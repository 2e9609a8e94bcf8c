"""TFC surrogates: tensor-product Legendre fits on a collocation mesh (thesis §3.2, §3.6).

A fitted surrogate approximates ``n_outputs`` functions of ``d`` physical inputs
x_j ∈ [a_j, b_j]::

    f_o(x) = Σ_{k_1 … k_d} ξ[o, k_1, …, k_d] · P_{k_1}(z_1) ⋯ P_{k_d}(z_d),
    z_j = (x_j − a_j) c_j − 1,   c_j = 2 / (b_j − a_j)

with N_j Legendre polynomials on axis j (the N_1⋯N_d products are the
"manifolds" of §3.2.1). Derivatives come from the Legendre derivative
recurrences times c_j (first) or c_j c_k (second, mixed included), eq. 3.10.

Fitting (§3.2.1). On a full tensor mesh the least-squares matrix is the
Kronecker product A_1 ⊗ … ⊗ A_d of the per-axis Legendre matrices
(A_j: n_j × N_j), and its pseudo-inverse is A_1⁺ ⊗ … ⊗ A_d⁺. ξ is therefore
obtained by applying each small A_j⁺ along its own axis of the data; the
∏n × ∏N matrix is never formed (for 30⁴ nodes and N = 6 it would take 8.4 GB).

Evaluation. The per-axis Legendre matrices are built with the points on the
last, contiguous axis. The axes are split in a prefix and a suffix: the suffix
axes are combined into one Khatri–Rao (row-wise Kronecker) matrix that a
single BLAS product applies to ξ, the prefix axes are then summed out one at a
time. The split is chosen to keep the intermediate arrays small (for d = 3 the
last two axes form the suffix).

Units: inputs and domains are in the caller's physical units (radians, ft,
ft/s, …); outputs are in the units of the fitted data; a gradient entry is
output units per input unit, a Hessian entry per product of input units.
"""

from __future__ import annotations

import copy
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from hvtfc.errors import DomainError, InputError
from hvtfc.kernels import KernelFallback
from hvtfc.kernels.tfc import point_axes, point_pack, values_one
from hvtfc.surrogates.blocked import evaluate_blocked, unit
from hvtfc.surrogates.legendre import cgl_nodes, legendre_rows, to_unit

__all__ = ["OUTSIDE_POLICIES", "TFCSurrogate", "prepare_inputs"]

#: What to do with an input outside its domain: raise DomainError, return NaN
#: at that point, or evaluate the model there anyway.
OUTSIDE_POLICIES = ("raise", "nan", "extrapolate")

#: Inputs this close outside a domain (relative to its width) count as inside:
#: they are rounding error of the caller's arithmetic, not extrapolation.
DOMAIN_SLACK = 1e-12

_FORMAT_VERSION = 1


#: Up to this many points, evaluation takes the direct small-input path.
_SMALL_POINTS = 32


def prepare_inputs(
    inputs: Sequence,
    domains: np.ndarray,
    names: Sequence[str],
    outside: str,
) -> tuple[list[np.ndarray], tuple[int, ...], np.ndarray | None]:
    """Validate and flatten the inputs of a surrogate evaluation.

    Broadcasts the ``d`` ``inputs`` together (``names`` label them in errors), checks that each is finite (always:
    InputError naming input and index) and inside ``domains`` according to
    ``outside``. Returns the flattened float inputs, the broadcast shape, and
    for ``outside="nan"`` a boolean mask of the points outside the domain (or
    None when all are inside). Under ``"nan"`` the outside values are replaced
    by the domain midpoint in the returned arrays, so that the caller computes
    something harmless there before writing NaN.
    """
    d = len(domains)
    if outside not in OUTSIDE_POLICIES:
        raise InputError(f"outside must be one of {OUTSIDE_POLICIES}, got {outside!r}")
    if len(inputs) != d:
        raise InputError(f"expected {d} inputs ({', '.join(names)}), got {len(inputs)}")
    try:
        arrays = [np.asarray(x, dtype=float) for x in inputs]
    except (TypeError, ValueError) as exc:
        raise InputError(f"inputs must be real numbers or arrays of them: {exc}") from None
    try:
        arrays = np.broadcast_arrays(*arrays)
    except ValueError:
        shapes = ", ".join(f"{n}: {a.shape}" for n, a in zip(names, arrays, strict=True))
        raise InputError(f"inputs do not broadcast together ({shapes})") from None
    shape = arrays[0].shape if arrays else ()
    flat = [a.reshape(-1) for a in arrays]
    for x, name in zip(flat, names, strict=True):
        finite = np.isfinite(x)
        if not finite.all():
            p = int(np.flatnonzero(~finite)[0])
            raise InputError(
                f"input {name!r} has a non-finite value {float(x[p])!r} at index "
                f"{_index(p, shape)}"
            )
    mask = None
    for j, (x, name) in enumerate(zip(flat, names, strict=True)):
        a, b = float(domains[j, 0]), float(domains[j, 1])
        slack = DOMAIN_SLACK * (b - a)
        bad = (x < a - slack) | (x > b + slack)
        if outside == "extrapolate" or not bad.any():
            continue
        if outside == "raise":
            idx = np.flatnonzero(bad)
            p = int(idx[0])
            more = f" ({idx.size} points outside in all)" if idx.size > 1 else ""
            raise DomainError(
                f"input {name!r} = {float(x[p])!r} at index {_index(p, shape)} is outside "
                f"the allowed interval [{a!r}, {b!r}]{more}"
            )
        flat[j] = np.where(bad, 0.5 * (a + b), x)
        mask = bad if mask is None else (mask | bad)
    return flat, shape, mask


@dataclass(frozen=True, eq=False)
class TFCSurrogate:
    """A fitted tensor-product Legendre surrogate of ``n_outputs`` functions of ``d`` inputs.

    Attributes
    ----------
    domains : (d, 2) float array, the interval [a_j, b_j] of each input, in its units.
    basis : tuple of d ints, N_j Legendre polynomials on axis j (may differ per axis).
    xi : (n_outputs, N_1, …, N_d) float array, the weights ξ (output units).
    output_names, input_names : names used in messages and by storage.
    outside : default out-of-domain policy, one of ``OUTSIDE_POLICIES``.
    fit_residual_max, fit_residual_rms : (n_outputs,) arrays, max |fit − data| and
        RMS of (fit − data) at the collocation nodes (output units); NaN when the
        surrogate was not made by a fit.
    """

    domains: np.ndarray
    basis: tuple[int, ...]
    xi: np.ndarray
    output_names: tuple[str, ...] = ()
    input_names: tuple[str, ...] = ()
    outside: str = "raise"
    fit_residual_max: np.ndarray | None = None
    fit_residual_rms: np.ndarray | None = None

    def __post_init__(self) -> None:
        domains = _as_domains(self.domains)
        d = domains.shape[0]
        basis = _as_sizes(self.basis, d)
        xi = np.array(self.xi, dtype=float)
        if xi.ndim != d + 1 or xi.shape[1:] != basis:
            raise InputError(
                f"xi must have shape (n_outputs, {', '.join(map(str, basis))}), got {xi.shape}"
            )
        if xi.shape[0] < 1:
            raise InputError("xi must hold at least one output")
        if not np.isfinite(xi).all():
            raise InputError("xi has non-finite entries")
        n_out = xi.shape[0]
        out_names = _as_names(self.output_names, n_out, "output", "y")
        in_names = _as_names(self.input_names, d, "input", "x")
        if self.outside not in OUTSIDE_POLICIES:
            raise InputError(f"outside must be one of {OUTSIDE_POLICIES}, got {self.outside!r}")
        rmax = _as_residual(self.fit_residual_max, n_out, "fit_residual_max")
        rrms = _as_residual(self.fit_residual_rms, n_out, "fit_residual_rms")
        for arr in (domains, xi, rmax, rrms):
            arr.setflags(write=False)
        setattr_ = object.__setattr__
        setattr_(self, "domains", domains)
        setattr_(self, "basis", basis)
        setattr_(self, "xi", xi)
        setattr_(self, "output_names", out_names)
        setattr_(self, "input_names", in_names)
        setattr_(self, "fit_residual_max", rmax)
        setattr_(self, "fit_residual_rms", rrms)
        # derived once (not fields): the scale factors and ξ as a (∏N, n_out) matrix
        scale = 2.0 / (domains[:, 1] - domains[:, 0])
        scale.setflags(write=False)
        setattr_(self, "_scale", scale)
        setattr_(self, "_xi_t", np.ascontiguousarray(xi.reshape(n_out, -1).T))
        # the point kernel's per-axis (a, c, lower, upper, N); lower/upper include the slack
        setattr_(self, "_point_axes", point_axes(domains, basis, DOMAIN_SLACK))

    def with_scaled_outputs(self, factors: dict[int, float]) -> TFCSurrogate:
        """The same surrogate with output ``i``'s weights multiplied by ``factors[i]`` (the fit is
        linear in them: values and derivatives scale exactly).

        Args:
            factors: output index -> factor [-] (finite).

        A copy of this (validated) surrogate with only ξ changed, not validated again.
        """
        xi = np.array(self.xi, dtype=float)
        for i, f in factors.items():
            xi[i] *= f
        if not np.isfinite(xi).all():
            raise InputError(f"scaling the outputs by {factors} makes xi non-finite")
        xi.setflags(write=False)
        out = copy.copy(self)
        object.__setattr__(out, "xi", xi)
        object.__setattr__(out, "_xi_t", np.ascontiguousarray(xi.reshape(xi.shape[0], -1).T))
        return out

    # ------------------------------------------------------------------ sizes
    @property
    def n_inputs(self) -> int:
        """Number of inputs d."""
        return len(self.basis)

    @property
    def n_outputs(self) -> int:
        """Number of fitted outputs."""
        return self.xi.shape[0]

    @property
    def n_manifolds(self) -> int:
        """Number of tensor-product basis functions per output, ∏ N_j (eq. 3.4)."""
        return math.prod(self.basis)

    @property
    def nbytes(self) -> int:
        """Bytes held by ξ (the whole model, Table 3.3's "Memory")."""
        return int(self.xi.nbytes)

    @property
    def scale(self) -> np.ndarray:
        """Domain scale factors c_j = 2 / (b_j − a_j) (1 / input units), eq. 3.2."""
        return self._scale

    # ---------------------------------------------------------------- fitting
    @classmethod
    def fit_tensor(
        cls,
        axes_points: Sequence,
        values,
        basis: int | Sequence[int],
        domains,
        *,
        output_names: Sequence[str] = (),
        input_names: Sequence[str] = (),
        outside: str = "raise",
    ) -> TFCSurrogate:
        """Least-squares fit on a full tensor mesh, axis by axis through the Kronecker structure.

        Parameters
        ----------
        axes_points : d 1-D arrays, the physical nodes of each axis (inside ``domains``;
            CGL nodes from :func:`hvtfc.surrogates.legendre.cgl_nodes` are the usual
            choice, any distinct nodes work).
        values : (n_outputs, n_1, …, n_d) data on the mesh
            ``meshgrid(*axes_points, indexing="ij")``.
        basis : N_j per axis (an int means the same N on every axis); n_j ≥ N_j.
        domains : (d, 2) intervals [a_j, b_j].
        output_names, input_names : names used in messages and by storage.
        outside : the out-of-domain policy, one of ``OUTSIDE_POLICIES``.

        The result equals the dense least-squares solution of
        ``(A_1 ⊗ … ⊗ A_d) ξ = y``; its residual at the nodes is stored in
        ``fit_residual_max`` and ``fit_residual_rms``.
        """
        doms = _as_domains(domains)
        d = doms.shape[0]
        basis = _as_sizes(basis, d)
        if len(axes_points) != d:
            raise InputError(f"expected {d} node arrays (one per domain), got {len(axes_points)}")
        names = _as_names(input_names, d, "input", "x")
        y = np.asarray(values, dtype=float)
        if y.ndim != d + 1:
            raise InputError(
                f"values must have shape (n_outputs, n_1, …, n_{d}), got {y.shape}"
            )
        if not np.isfinite(y).all():
            raise InputError("values has non-finite entries")
        mats, pinvs = [], []
        for j, pts in enumerate(axes_points):
            x = np.asarray(pts, dtype=float)
            if x.ndim != 1 or x.size != y.shape[j + 1]:
                raise InputError(
                    f"nodes of input {names[j]!r} must be 1-D of length {y.shape[j + 1]} "
                    f"(values axis {j + 1}), got shape {x.shape}"
                )
            (x,), _, _ = prepare_inputs([x], doms[j : j + 1], names[j : j + 1], "raise")
            if x.size < basis[j]:
                raise InputError(
                    f"input {names[j]!r}: {x.size} nodes cannot determine {basis[j]} polynomials"
                )
            A = legendre_rows(to_unit(x, *doms[j]), basis[j])[0].T  # (n_j, N_j)
            pinv, _, rank, _ = np.linalg.lstsq(A, np.eye(x.size), rcond=None)
            if rank < basis[j]:
                raise InputError(
                    f"input {names[j]!r}: the nodes determine only {rank} of {basis[j]} "
                    "polynomials (repeated nodes?)"
                )
            mats.append(A)
            pinvs.append(pinv)  # (N_j, n_j)
        xi = _apply_per_axis(y, pinvs)
        resid = _apply_per_axis(xi, mats) - y
        flat = resid.reshape(resid.shape[0], -1)
        return cls(
            domains=doms,
            basis=basis,
            xi=xi,
            output_names=tuple(output_names),
            input_names=names,
            outside=outside,
            fit_residual_max=np.abs(flat).max(axis=1),
            fit_residual_rms=np.sqrt(np.mean(flat**2, axis=1)),
        )

    @classmethod
    def fit_function(
        cls,
        func: Callable[..., np.ndarray],
        domains,
        basis: int | Sequence[int],
        n_points: int | Sequence[int] = 30,
        **kwargs,
    ) -> TFCSurrogate:
        """Fit ``func`` sampled on the CGL mesh of ``n_points`` nodes per input (§3.2).

        ``func(*mesh)`` receives the d arrays of ``meshgrid(..., indexing="ij")``
        and returns ``(n_outputs, n_1, …, n_d)`` values. ``domains`` are the
        ``(d, 2)`` intervals, ``basis`` the number of polynomials per axis (an
        int for all). Keyword arguments go to :meth:`fit_tensor`.
        """
        doms = _as_domains(domains)
        d = doms.shape[0]
        counts = _as_sizes(n_points, d)
        axes = [cgl_nodes(n, a, b) for n, (a, b) in zip(counts, doms, strict=True)]
        values = np.asarray(func(*np.meshgrid(*axes, indexing="ij")), dtype=float)
        return cls.fit_tensor(axes, values, basis, doms, **kwargs)

    # ------------------------------------------------------------- evaluation
    def evaluate(self, *inputs, derivatives: int = 0, outside: str | None = None):
        """Evaluate the surrogate at physical inputs (broadcast together).

        Parameters
        ----------
        *inputs : d arrays (or scalars) of physical input values.
        derivatives : 0 → values; 1 → (values, gradient); 2 → (values, gradient, Hessian).
        outside : overrides the surrogate's ``outside`` policy for this call.

        Returns
        -------
        values : (n_outputs, *shape)
        gradient : (n_outputs, d, *shape), ∂f_o/∂x_j
        Hessian : (n_outputs, d, d, *shape), ∂²f_o/∂x_j∂x_k (symmetric)
        """
        if derivatives not in (0, 1, 2) or isinstance(derivatives, bool):
            raise InputError(f"derivatives must be 0, 1 or 2, got {derivatives!r}")
        policy = self.outside if outside is None else outside
        flat, shape, mask = prepare_inputs(inputs, self.domains, self.input_names, policy)
        if 0 < flat[0].size <= _SMALL_POINTS:
            out = self._evaluate_small(flat, derivatives)
        else:
            out = self._evaluate_flat(flat, derivatives)
        if mask is not None:
            for arr in out:
                arr[..., mask] = np.nan
        out = tuple(arr.reshape(arr.shape[:-1] + shape) for arr in out)
        return out[0] if derivatives == 0 else out

    def __call__(self, *inputs, derivatives: int = 0, outside: str | None = None):
        """Same as :meth:`evaluate`."""
        return self.evaluate(*inputs, derivatives=derivatives, outside=outside)

    def point_pack(self, order: int = 1) -> np.ndarray:
        """The fit as one array for :func:`hvtfc.kernels.tfc.point_into_k` (one point per call, from Python).

        Args:
            order: 0 (values), 1 (and the gradient) or 2 (and the Hessian).

        Strict (not ok outside the accepted intervals) unless the fit extrapolates;
        :func:`hvtfc.kernels.tfc.pack_views` gives the input and output blocks.
        """
        if order not in (0, 1, 2):
            raise InputError(f"order must be 0, 1 or 2, got {order!r}")
        return point_pack(self._point_axes, self._xi_t, self.outside != "extrapolate", order)

    def evaluate_point(self, *values: float) -> np.ndarray:
        """Values ``(n_outputs,)`` at one point given as d Python floats (physical units).

        For single trajectories and the optimal control rollouts: the kernel
        :func:`hvtfc.kernels.tfc.values_one`. A point the kernel leaves to the
        array path (not finite, or outside the domain under the ``raise`` or
        ``nan`` policy) goes through :meth:`evaluate`, so errors and NaNs are
        exactly the array path's.
        """
        try:
            return values_one(self._point_axes, self._xi_t, values, self.outside != "extrapolate")
        except KernelFallback:
            if len(values) != self.n_inputs:
                return self.evaluate(*values)  # raises the wrong-count InputError
            return self.evaluate(*(np.array([float(x)]) for x in values))[:, 0]

    def _evaluate_small(self, x: list[np.ndarray], order: int) -> tuple[np.ndarray, ...]:
        """The same result for a handful of points (a trajectory's single node).

        One Khatri–Rao row per point of all axes' Legendre rows, multiplied by ξ
        as a matrix: a few small numpy calls instead of the blocked machinery,
        whose fixed cost dominates below ~``_SMALL_POINTS`` points.
        """
        d, basis, n_out = self.n_inputs, self.basis, self.n_outputs
        n_pts = x[0].size
        rows = []
        for j in range(d):
            a, c = self.domains[j, 0], self.scale[j]
            rows.append(legendre_rows((x[j] - a) * c - 1.0, basis[j], order))  # (order+1, N_j, P)
        xi_t = self._xi_t  # (∏N, n_out)

        def product(orders) -> np.ndarray:
            phi = rows[0][orders[0]].T  # (P, N_1)
            for j in range(1, d):
                phi = (phi[:, :, None] * rows[j][orders[j]].T[:, None, :]).reshape(n_pts, -1)
            return (phi @ xi_t).T  # (n_out, P)

        values = product((0,) * d)
        if order == 0:
            return (values,)
        grad = np.empty((n_out, d, n_pts))
        for j in range(d):
            grad[:, j] = product(unit(d, j)) * self.scale[j]
        if order == 1:
            return values, grad
        hess = np.empty((n_out, d, d, n_pts))
        for j in range(d):
            for k in range(j, d):
                hess[:, j, k] = product(unit(d, j, k)) * (self.scale[j] * self.scale[k])
                hess[:, k, j] = hess[:, j, k]
        return values, grad, hess

    def _evaluate_flat(self, x: list[np.ndarray], order: int) -> tuple[np.ndarray, ...]:
        """Values (and derivatives up to ``order``) at d flat arrays of physical inputs, in blocks.

        See :func:`hvtfc.surrogates.blocked.evaluate_blocked`.
        """
        return evaluate_blocked(self.xi, self.basis, self.domains[:, 0], self.scale, x, order)

    # ---------------------------------------------------------------- storage
    def to_arrays(self) -> dict[str, np.ndarray]:
        """Everything needed to rebuild the surrogate, as numpy arrays.

        Every entry can go straight into an HDF5 dataset: numbers as arrays
        (0-d for scalars), text as UTF-8 bytes (``kind``, ``outside``, the
        names). :meth:`from_arrays` accepts the dict back, also as read from
        HDF5 (numpy scalars, bytes or str).
        """
        return {
            "kind": np.array(b"TFCSurrogate"),
            "format_version": np.array(_FORMAT_VERSION),
            "domains": self.domains.copy(),
            "basis": np.array(self.basis, dtype=np.int64),
            "xi": self.xi.copy(),
            "output_names": _encode_names(self.output_names),
            "input_names": _encode_names(self.input_names),
            "outside": np.array(self.outside.encode()),
            "fit_residual_max": self.fit_residual_max.copy(),
            "fit_residual_rms": self.fit_residual_rms.copy(),
        }

    @classmethod
    def from_arrays(cls, arrays: Mapping) -> TFCSurrogate:
        """Rebuild a surrogate from ``arrays``, :meth:`to_arrays` output (InputError if it is not one)."""
        _check_kind(arrays, "TFCSurrogate", _FORMAT_VERSION)
        try:
            return cls(
                domains=np.asarray(arrays["domains"]),
                basis=tuple(int(n) for n in np.asarray(arrays["basis"]).reshape(-1)),
                xi=np.asarray(arrays["xi"]),
                output_names=_decode_names(arrays["output_names"]),
                input_names=_decode_names(arrays["input_names"]),
                outside=_decode_str(arrays["outside"]),
                fit_residual_max=np.asarray(arrays["fit_residual_max"]),
                fit_residual_rms=np.asarray(arrays["fit_residual_rms"]),
            )
        except KeyError as exc:
            raise InputError(f"stored TFCSurrogate lacks the entry {exc}") from None


# -------------------------------------------------------------------- helpers
def _apply_per_axis(y: np.ndarray, mats: Sequence[np.ndarray]) -> np.ndarray:
    """Apply mats[j] (m_j × n_j) along axis j + 1 of y (n_out, n_1, …, n_d).

    Contracting axis 1 and appending the new axis at the end d times cycles
    the axes back into order: the Kronecker product applied without forming it.
    """
    for m in mats:
        y = np.tensordot(y, m, axes=([1], [1]))
    return y


def _as_domains(domains) -> np.ndarray:
    try:
        doms = np.array(domains, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"domains must be a (d, 2) array of numbers, got {domains!r}") from None
    if doms.ndim != 2 or doms.shape[1] != 2 or doms.shape[0] < 1:
        raise InputError(f"domains must have shape (d, 2), got {doms.shape}")
    if not np.isfinite(doms).all() or not (doms[:, 0] < doms[:, 1]).all():
        raise InputError(f"every domain must be finite with a < b, got {doms.tolist()}")
    return doms


def _as_sizes(sizes, d: int) -> tuple[int, ...]:
    """Per-axis sizes from an int (same on every axis) or a sequence of d ints."""
    if _is_int(sizes):
        sizes = (sizes,) * d
    try:
        ok = len(sizes) == d and all(_is_int(n) and n >= 1 for n in sizes)
    except TypeError:
        ok = False
    if not ok:
        raise InputError(f"expected {d} positive integer sizes, got {sizes!r}")
    return tuple(int(n) for n in sizes)


def _is_int(value) -> bool:
    return isinstance(value, (int, np.integer)) and not isinstance(value, bool)


def _index(p: int, shape: tuple[int, ...]) -> tuple[int, ...]:
    """Multi-index of flat position p in shape, as plain ints for messages."""
    return tuple(int(i) for i in np.unravel_index(p, shape)) if shape else ()


def _as_names(names, n: int, what: str, prefix: str) -> tuple[str, ...]:
    if names is None or len(names) == 0:
        return tuple(f"{prefix}{i}" for i in range(n))
    out = tuple(str(x) for x in names)
    if len(out) != n:
        raise InputError(f"expected {n} {what} names, got {len(out)}: {out}")
    if len(set(out)) != n:
        raise InputError(f"{what} names must be distinct, got {out}")
    return out


def _as_residual(value, n: int, name: str) -> np.ndarray:
    if value is None:
        return np.full(n, np.nan)
    arr = np.array(value, dtype=float).reshape(-1)
    if arr.shape != (n,):
        raise InputError(f"{name} must have shape ({n},), got {arr.shape}")
    return arr


def _encode_names(names: Sequence[str]) -> np.ndarray:
    return np.array([n.encode("utf-8") for n in names], dtype="S")


def _decode_str(value) -> str:
    if isinstance(value, np.ndarray):
        value = value.reshape(-1)[0] if value.size == 1 else value
    if isinstance(value, (bytes, np.bytes_)):
        return bytes(value).decode("utf-8")
    return str(value)


def _decode_names(value) -> tuple[str, ...]:
    return tuple(_decode_str(v) for v in np.asarray(value).reshape(-1))


def _check_kind(arrays: Mapping, kind: str, version: int) -> None:
    """Check that stored arrays hold a ``kind`` object of format ``version``."""
    got = _decode_str(arrays["kind"]) if "kind" in arrays else "nothing"
    if got != kind:
        raise InputError(f"expected stored {kind}, got {got}")
    stored = int(np.asarray(arrays.get("format_version", -1)))
    if stored != version:
        raise InputError(f"stored {kind} has format version {stored}, expected {version}")
