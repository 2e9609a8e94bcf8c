"""Configuration: TOML files loaded into frozen, typed dataclasses.

Every section of the packaged ``hvtfc/configs/default.toml`` maps to one dataclass below. The
loader checks each key against the dataclass: an unknown key, a missing key,
a value of the wrong type or outside its allowed range raises
:class:`ConfigError` naming the file, the key, the value and what is allowed.
Allowed ranges live in each field's metadata (``bounded(lo, hi)``).
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
import types
import typing
from dataclasses import dataclass, field
from pathlib import Path

from hvtfc.errors import ConfigError


def bounded(lo=None, hi=None, *, default=dataclasses.MISSING, choices=None, length=None, lo_open=False):
    """A dataclass field with an allowed range, choices or list length.

    ``lo_open=True`` excludes ``lo`` itself (a physical constant that must be
    strictly positive, or γ > 1).

    Args:
        lo: the smallest allowed value (None: no lower bound), in the field's unit.
        hi: the largest allowed value (None: no upper bound), in the field's unit.
        default: the field's default (none: the key is required).
        choices: the allowed values (None: any in range).
        length: the required list length (None: a scalar field).
        lo_open: exclude ``lo`` itself.
    """
    md = {"lo": lo, "hi": hi, "choices": choices, "length": length, "lo_open": lo_open}
    return field(default=default, metadata=md)


@dataclass(frozen=True)
class Constants:
    gamma: float = bounded(1.0, 2.0, lo_open=True)  # ratio of specific heats [-], > 1
    g: float = bounded(0.0, 100.0)  # gravity [ft/s^2]
    p_sl: float = bounded(0.0, 1e5, lo_open=True)  # sea-level pressure [psf], > 0
    t_sl: float = bounded(0.0, 1e4, lo_open=True)  # sea-level temperature [R], > 0
    a_sl: float = bounded(0.0, 1e5, lo_open=True)  # sea-level speed of sound [ft/s], > 0


@dataclass(frozen=True)
class AtmosphereCfg:
    earth_radius_ft: float = bounded(1e6, 1e9)
    z_min_ft: float = bounded(0.0, 282152.0)
    z_max_ft: float = bounded(0.0, 282152.0)


@dataclass(frozen=True)
class VehicleCfg:
    tau_u: float = bounded(0.0, 1.5)
    tau_l: float = bounded(0.0, 1.5)
    tau_a: float = bounded(0.0, 1.5)
    length_upper: float = bounded(0.0, 1e4)
    length_fore: float = bounded(0.0, 1e4)
    length_nacelle: float = bounded(0.0, 1e4)
    length_aft: float = bounded(0.0, 1e4)
    elevon_s: float = bounded(0.0, 1e4)
    elevon_h: float = bounded(-1e3, 1e3)
    elevon_chord: float = bounded(0.0, 1e4, lo_open=True)  # [ft], > 0
    elevon_limit: float = bounded(0.0, 1.5, lo_open=True)  # [rad], > 0
    mass: float = bounded(0.0, 1e9, lo_open=True)  # [slug/ft], > 0
    iyy: float = bounded(0.0, 1e12, lo_open=True)  # [slug ft^2/ft], > 0
    h_cg: float = bounded(-1e3, 1e3)
    variant: str = bounded(choices=("stable", "unstable"))
    s_cg: dict[str, float] = bounded()  # noqa: RUF009  (bounded returns a dataclasses.field)


@dataclass(frozen=True)
class Domains:
    altitude: tuple[float, float] = bounded(0.0, 282152.0, length=2)
    velocity: tuple[float, float] = bounded(0.0, 1e5, length=2)
    mach: tuple[float, float] = bounded(1.0, 50.0, length=2)
    alpha: tuple[float, float] = bounded(-1.5, 1.5, length=2)
    elevon: tuple[float, float] = bounded(-1.5, 1.5, length=2)
    trimmed_alpha: tuple[float, float] = bounded(-1.5, 1.5, length=2)


@dataclass(frozen=True)
class MeshCfg:
    full_state: int = bounded(2, 200)
    trimmed: int = bounded(2, 400)
    four_input: int = bounded(2, 60)


@dataclass(frozen=True)
class TFCCfg:
    basis: tuple[int, int, int] = bounded(1, 60)  # (M, alpha, elevon)
    basis_trimmed: tuple[int, int] = bounded(1, 60)  # (M, alpha)
    basis_temperature: tuple[int, int] = bounded(1, 60)  # (M, alpha)
    basis_four_input: tuple[int, int, int, int] = bounded(1, 30)  # (z, v, alpha, elevon)
    basis_sweep: tuple[int, ...] = bounded(1, 60)


@dataclass(frozen=True)
class LookupCfg:
    nodes: int = bounded(2, 200)


@dataclass(frozen=True)
class TestSetCfg:
    samples: int = bounded(1, 10_000_000)
    seed: int = bounded(0, 2**63 - 1)


@dataclass(frozen=True)
class CompareCfg:
    repeats: int = bounded(1, 1000)


@dataclass(frozen=True)
class DispersionCfg:
    samples: int = bounded(1, 1_000_000)
    seed: int = bounded(0, 2**63 - 1)
    sigma: tuple[float, ...] = bounded(0.0, 1e6, length=6)
    chunk_samples: int = bounded(1, 1_000_000)  # samples per batch chunk (the same chunks wherever they run)


@dataclass(frozen=True)
class SimulationCfg:
    rtol: float = bounded(1e-14, 1e-1)
    atol: float = bounded(1e-14, 1e3)
    max_step: float = bounded(1e-6, 1e4)
    rk4_dt: float = bounded(1e-6, 10.0)
    zero_moment_dt: float = bounded(1e-6, 100.0)
    feedback_gain: float = bounded(-1e3, 1e3)
    start: tuple[float, ...] = bounded(-1e9, 1e9, length=6)
    zero_moment_tf: float = bounded(0.0, 1e5)
    full_state_tf: float = bounded(0.0, 1e5)
    q_amplitude: float = bounded(-1.0, 1.0)
    q_period: float = bounded(1e-6, 1e6)
    elevon_mean: float = bounded(-1.5, 1.5)
    elevon_amplitude: float = bounded(-1.5, 1.5)
    elevon_period: float = bounded(1e-6, 1e6)
    dispersion: DispersionCfg = bounded()  # noqa: RUF009


@dataclass(frozen=True)
class _OCPCommon:
    """Keys every optimal control problem has (horizon, cost weight, DPIP settings)."""

    tf: float = bounded(1e-6, 1e5)  # horizon [s]
    nodes: int = bounded(3, 100_000)
    weight: float = bounded(0.0, 1e12)  # cost weight
    step_scaling: float = bounded(1e-6, 1.0)  # the thesis's a
    tol_u: float = bounded(1e-14, 1.0)  # thesis stop: max |du|
    max_iter: int = bounded(1, 100_000)
    hessian: str = bounded(choices=("full", "gauss-newton"))  # with surrogate aerodynamics
    hessian_direct: str = bounded(choices=("full", "gauss-newton"))  # with the panel model
    stop_rule: str = bounded(choices=("thesis", "kkt", "either"))
    kkt_tol: float = bounded(1e-14, 1.0)
    mu0: float = bounded(1e-12, 1e3)  # initial barrier
    full_step_mu: float = bounded(0.0, 1e3)  # end-game: a -> 1 once mu <= this (0: never, the thesis)
    full_step_kkt: float = bounded(0.0, 1e12)  # ... and the KKT error <= this
    barrier_factor: float = bounded(1e-6, 0.999)  # kappa of mu <- max(tol/10, min(kappa mu, mu^theta))
    barrier_power: float = bounded(1.0, 3.0)  # theta
    subproblem_tol: float = bounded(1e-6, 1e9)  # barrier drops once the subproblem error <= this * mu
    infeasibility_tol: float = bounded(0.0, 1e9)  # ... and the infeasibility <= this * mu (0: no such test)
    barrier_updates: int = bounded(1, 100)  # barrier drops allowed per iteration
    dual_step: str = bounded(choices=("separate", "joint"))  # dual step length (IPOPT) or the primal's
    predicted_boundary: bool = bounded()  # skip the trials the linearised step takes past the boundary rule


@dataclass(frozen=True)
class FlyableCfg:
    """The flyable variant of a problem (``[ocpN.flyable]``): path constraints between the nodes."""

    between: str = bounded(choices=("nodes", "stages", "samples"))  # where else the path constraints hold
    samples: int = bounded(2, 1000)  # points per interval with between = "samples" (S - 1 between the nodes)


@dataclass(frozen=True)
class OCP1FlyableCfg(FlyableCfg):
    elevon_rate_max: float = bounded(0.0, 1e3)  # |d delta_e / dt| bound [rad/s]; 0: no bound
    rate_weight: float = bounded(0.0, 1e12)  # rate penalty weight; 0: none


@dataclass(frozen=True)
class OCP1Cfg(_OCPCommon):
    alpha_ref: float = bounded(-1.5, 1.5)  # tracked angle of attack [rad]
    flyable: OCP1FlyableCfg = bounded()  # noqa: RUF009


@dataclass(frozen=True)
class OCP2Cfg(_OCPCommon):
    flyable: FlyableCfg = bounded()  # noqa: RUF009
    zone_search_tol: float = bounded(1e-14, 1e3)  # KKT tolerance of the solves that settle the zone node sets
    above_x: tuple[float, float] = bounded(-1e9, 1e9, length=2)  # zone 1 x range [ft]
    above_z: float = bounded(0.0, 282152.0)  # zone 1: z >= above_z [ft]
    below_x: tuple[float, float] = bounded(-1e9, 1e9, length=2)  # zone 2 x range [ft]
    below_z: float = bounded(0.0, 282152.0)  # zone 2: z <= below_z [ft]


@dataclass(frozen=True)
class OCP3Cfg(_OCPCommon):
    flyable: FlyableCfg = bounded()  # noqa: RUF009
    t_limit: float = bounded(0.0, 1e5)  # T_max limit [R]


@dataclass(frozen=True)
class SolveCfg:
    problems: tuple[int, ...] = bounded(1, 3)
    aero: tuple[str, ...] = bounded(choices=("tfc", "direct"))
    variants: tuple[str, ...] = bounded(choices=("thesis", "flyable"))  # the thesis's problems and/or the flyable ones


@dataclass(frozen=True)
class CarlemanCfg:
    epsilon: float = bounded(-10.0, 10.0)
    order: int = bounded(1, 20)
    x0: float = bounded(-1e3, 1e3)
    xf: float = bounded(-1e3, 1e3)
    tf: float = bounded(1e-6, 1e3)
    nodes: int = bounded(3, 100_000)


@dataclass(frozen=True)
class ClosedLoopDispersionsCfg:
    """Means and 1-sigma spreads of the truth plant's dispersions (hvtfc.guidance.dispersions).

    Spreads may be given negative here: each case then reports the error (the run goes on)."""

    density_scale: float = bounded(-1e3, 1e3)  # mean truth density / model density [-]
    density_sigma: float = bounded(-1e3, 1e3)
    temperature_offset_R: float = bounded(-1e3, 1e3)  # mean truth temperature offset [R]
    temperature_sigma_R: float = bounded(-1e3, 1e3)
    lift_sigma: float = bounded(-1e3, 1e3)  # truth lift = (1 + eps) lift, eps ~ N(0, sigma)
    drag_sigma: float = bounded(-1e3, 1e3)
    moment_sigma: float = bounded(-1e3, 1e3)
    altitude_sigma_ft: float = bounded(-1e6, 1e6)  # initial-state errors
    velocity_sigma_fps: float = bounded(-1e6, 1e6)
    gamma_sigma_rad: float = bounded(-10.0, 10.0)
    alpha_sigma_rad: float = bounded(-10.0, 10.0)
    wind_fps: float = bounded(-1e4, 1e4)  # constant vertical wind, positive up [ft/s]
    wind_sigma_fps: float = bounded(-1e4, 1e4)


@dataclass(frozen=True)
class ClosedLoopCfg:
    """Receding-horizon guidance against the dispersed panel model, as a Monte Carlo on Dask."""

    problem: int = bounded(1, 3)  # the OCP the stage flies
    cases: int = bounded(1, 1_000_000)
    seed: int = bounded(0, 2**63 - 1)
    replan_s: float = bounded(1e-6, 1e5)  # re-plan period [s], rounded to whole node intervals
    plant: str = bounded(choices=("zero-moment", "full-state"))  # truth model of OCP 2 and 3
    plant_dt: float = bounded(1e-4, 10.0)  # truth plant's RK4 step [s] (full-state: simulation.rk4_dt)
    warm_barrier: float = bounded(0.0, 1e3)  # smallest barrier a warm re-plan starts from
    warm_feedback: bool = bounded()  # a warm re-plan starts from the previous plan's feedback policy, not its controls
    replan_max_iter: int = bounded(1, 100_000)  # DPIP iteration limit of one re-plan
    replan_kkt_tol: float = bounded(1e-14, 1.0)  # KKT tolerance of a re-plan (the next one corrects)
    replan_linesearch_failures: int = bounded(1, 1000)  # consecutive failed line searches that end a re-plan's attempt
    replan_hessian: str = bounded(choices=("full", "gauss-newton", "problem"))  # "problem": the OCP's own
    full_hessian_stages: int = bounded(0, 100_000)  # re-plans with at most this many stages left: full Hessian
    full_hessian_after: int = bounded(0, 100_000)  # after this many fallbacks a flight's re-plans start full (0: never)
    fallback_hessian: str = bounded(choices=("full", "gauss-newton", "problem", "none"))  # 2nd attempt
    fallback_barrier: float = bounded(0.0, 1e3)  # smallest barrier the second attempt starts from
    fallback_max_iter: int = bounded(1, 100_000)  # DPIP iteration limit of the second attempt
    cold_start: bool = bounded()  # a re-plan whose warm attempts fail is solved once more from the OCP's cold start
    cold_start_after_failure: bool = bounded()  # ... also right after a failed re-plan
    zone_resolves: int = bounded(0, 100)  # re-solves of a failed re-plan with its own trajectory's zone node sets
    first_attempt_only_after: int = bounded(0, 100_000)  # consecutive failed re-plans after which they try once (0: never)
    terminal_weight: float = bounded(0.0, 1e12)  # re-plans' terminal penalty on the targets
    drift_gain: float = bounded(0.0, 10.0)  # re-plans aim the speed past v* by gain x drift rate x time left
    force_estimate_gain: float = bounded(0.0, 1.0)  # filter gain of the measured lift/drag factors (0: off)
    force_estimate_bounds: tuple[float, float] = bounded(0.01, 100.0, length=2)  # [lo, hi] a measured factor is clipped to [-]
    terminal_scale_ft: float = bounded(1e-6, 1e9)
    terminal_scale_fps: float = bounded(1e-6, 1e9)
    tol_altitude_ft: float = bounded(0.0, 1e9)  # success: terminal errors and margins within these
    tol_velocity_fps: float = bounded(0.0, 1e9)
    tol_alpha_rad: float = bounded(0.0, 10.0)
    tol_zone_ft: float = bounded(0.0, 1e9)
    tol_temperature_R: float = bounded(0.0, 1e9)
    workers: int = bounded(0, 4096)  # embedded LocalCluster worker processes (0: one per core)
    scheduler: str = bounded()  # tcp://HOST:PORT of an existing cluster ("" : embedded)
    retries: int = bounded(0, 100)
    dispersions: ClosedLoopDispersionsCfg = bounded()  # noqa: RUF009


@dataclass(frozen=True)
class ExecutorCfg:
    """Where simulate's dispersion batch and build-mesh's chunks run (hvtfc._executor).

    Not part of any stage key: the results are the same wherever the chunks run."""

    scheduler: str = bounded()  # tcp://HOST:PORT of an existing Dask cluster ("": embedded when needed)
    workers: int = bounded(0, 4096)  # embedded LocalCluster worker processes (0: one per core); > 0 asks for Dask
    retries: int = bounded(0, 100)  # extra attempts of a chunk that raised or whose worker died
    dispersion_min_samples: int = bounded(1, 1_000_000_000)  # from here a dispersion batch runs on Dask
    mesh_chunk_bytes: int = bounded(1, 2**50)  # a mesh needing more working memory [B] runs in chunks


@dataclass(frozen=True)
class Config:
    """The whole configuration; ``source`` is the file it came from."""

    constants: Constants
    atmosphere: AtmosphereCfg
    vehicle: VehicleCfg
    domains: Domains
    mesh: MeshCfg
    tfc: TFCCfg
    lookup: LookupCfg
    test_set: TestSetCfg
    compare: CompareCfg
    simulation: SimulationCfg
    ocp1: OCP1Cfg
    ocp2: OCP2Cfg
    ocp3: OCP3Cfg
    solve: SolveCfg
    carleman: CarlemanCfg
    closed_loop: ClosedLoopCfg
    executor: ExecutorCfg
    source: str = "<memory>"

    def section(self, *names: str) -> dict:
        """Plain-dict copy of some sections (for stage keys and provenance)."""
        return {n: dataclasses.asdict(getattr(self, n)) for n in names}


def _fail(src: str, key: str, value, allowed: str) -> ConfigError:
    return ConfigError(f"{src}: key '{key}' = {value!r} is invalid; expected {allowed}")


def _check_number(src, key, value, typ, md):
    if typ is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise _fail(src, key, value, "an integer")
    elif typ is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise _fail(src, key, value, "a number")
        value = float(value)
        if not math.isfinite(value):
            raise _fail(src, key, value, "a finite number")
    lo, hi, lo_open = md.get("lo"), md.get("hi"), md.get("lo_open", False)
    below = lo is not None and (value <= lo if lo_open else value < lo)
    if below or (hi is not None and value > hi):
        strict = f", strictly above {lo:g}" if lo_open else ""
        raise _fail(src, key, value, f"a value in [{lo:g}, {hi:g}]{strict}")
    return value


def _convert(src: str, key: str, value, typ, md):
    origin = typing.get_origin(typ)
    if dataclasses.is_dataclass(typ):
        if not isinstance(value, dict):
            raise _fail(src, key, value, "a table")
        return _build(typ, value, src, key + ".")
    if typ in (int, float):
        return _check_number(src, key, value, typ, md)
    if typ is bool:
        if not isinstance(value, bool):
            raise _fail(src, key, value, "true or false")
        return value
    if typ is str:
        if not isinstance(value, str):
            raise _fail(src, key, value, "a string")
        choices = md.get("choices")
        if choices and value not in choices:
            raise _fail(src, key, value, "one of " + ", ".join(choices))
        return value
    if origin is tuple:
        args = typing.get_args(typ)
        if not isinstance(value, list):
            raise _fail(src, key, value, "a list")
        n = md.get("length") or (len(args) if Ellipsis not in args else None)
        if n is not None and len(value) != n:
            raise _fail(src, key, value, f"a list of {n} values")
        if not value:
            raise _fail(src, key, value, "a non-empty list")
        elem = args[0]
        if elem is str:
            choices = md.get("choices") or ()
            for i, v in enumerate(value):
                if not isinstance(v, str) or (choices and v not in choices):
                    raise _fail(src, f"{key}[{i}]", v, "one of " + ", ".join(choices))
            return tuple(value)
        return tuple(_check_number(src, f"{key}[{i}]", v, elem, md) for i, v in enumerate(value))
    if origin is dict:
        if not isinstance(value, dict) or not value:
            raise _fail(src, key, value, "a non-empty table")
        return {k: _check_number(src, f"{key}.{k}", v, float, md) for k, v in value.items()}
    raise TypeError(f"unsupported config type {typ!r}")  # pragma: no cover


#: keys retired by the one-spelling rename (docs/model.md, "Names"): old key -> its new name
RENAMED_KEYS = {"domains.trim_alpha": "domains.trimmed_alpha", "mesh.zero_moment": "mesh.trimmed",
                "tfc.basis_zero_moment": "tfc.basis_trimmed"}


def _build(cls, data: dict, src: str, prefix: str = ""):
    hints = typing.get_type_hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls) if f.name != "source"}
    for k in data:
        if f"{prefix}{k}" in RENAMED_KEYS:
            raise ConfigError(f"{src}: key '{prefix}{k}' is now '{RENAMED_KEYS[prefix + k]}'; rename it")
        if k not in fields:
            raise ConfigError(
                f"{src}: unknown key '{prefix}{k}'; allowed keys: {', '.join(fields)}"
            )
    kwargs = {}
    for name, f in fields.items():
        if name not in data:
            raise ConfigError(f"{src}: missing key '{prefix}{name}'")
        typ = hints[name]
        if isinstance(typ, types.UnionType):  # pragma: no cover - not used
            typ = typing.get_args(typ)[0]
        kwargs[name] = _convert(src, prefix + name, data[name], typ, dict(f.metadata))
    return cls(**kwargs)


def _check_consistency(cfg: Config) -> None:
    src = cfg.source
    for name in ("altitude", "velocity", "mach", "alpha", "elevon", "trimmed_alpha"):
        lo, hi = getattr(cfg.domains, name)
        if not lo < hi:
            raise ConfigError(f"{src}: key 'domains.{name}' = [{lo}, {hi}] must have low < high")
    if cfg.vehicle.variant not in cfg.vehicle.s_cg:
        raise ConfigError(
            f"{src}: key 'vehicle.variant' = {cfg.vehicle.variant!r} has no entry in vehicle.s_cg "
            f"(has {', '.join(cfg.vehicle.s_cg)})"
        )
    if cfg.atmosphere.z_min_ft >= cfg.atmosphere.z_max_ft:
        raise ConfigError(f"{src}: atmosphere.z_min_ft must be below atmosphere.z_max_ft")
    lo, hi = cfg.closed_loop.force_estimate_bounds
    if not lo <= 1.0 <= hi:
        raise ConfigError(f"{src}: key 'closed_loop.force_estimate_bounds' = [{lo}, {hi}] must hold 1 "
                          "(low <= 1 <= high)")


#: configs shipped inside the package (``hvtfc/configs/NAME.toml``; the repository's ``configs/`` links to them).
PACKAGED_CONFIGS = ("default", "smoke")


def packaged_config(name: str = "default"):
    """The packaged config ``name`` (``default`` or ``smoke``) as an :mod:`importlib.resources` resource."""
    from importlib.resources import files

    if name not in PACKAGED_CONFIGS:
        raise ConfigError(f"no packaged config {name!r}; packaged: {', '.join(PACKAGED_CONFIGS)}")
    return files("hvtfc").joinpath("configs", f"{name}.toml")


def load_config(path: str | Path | None = None) -> Config:
    """Read and validate a TOML config file.

    ``path=None`` is the packaged default config (from any directory, also
    from an installed wheel); a bare name of a packaged config (``"smoke"``)
    that is not a file in the working directory is that packaged config.

    Raises:
        ConfigError: the file is missing, not valid TOML, or any key is invalid.
    """
    if path is None or (str(path) in PACKAGED_CONFIGS and not Path(path).exists()):
        res = packaged_config("default" if path is None else str(path))
        return _parse(res.read_bytes(), str(res))
    path = Path(path)
    src = str(path)
    try:
        raw = path.read_bytes()
    except FileNotFoundError:
        raise ConfigError(f"{src}: config file not found") from None
    except OSError as exc:
        raise ConfigError(f"{src}: cannot read config ({exc.strerror})") from None
    return _parse(raw, src)


def _parse(raw: bytes, src: str) -> Config:
    """The validated config from a file's bytes (``src`` names it in errors and provenance)."""
    try:
        # a UTF-8 byte-order mark (as some Windows editors write) is not part of the TOML text
        data = tomllib.loads(raw.removeprefix(b"\xef\xbb\xbf").decode("utf-8"))
    except tomllib.TOMLDecodeError as exc:
        raise ConfigError(f"{src}: not valid TOML ({exc})") from None
    except UnicodeDecodeError as exc:
        raise ConfigError(f"{src}: not valid TOML (not UTF-8 text at byte {exc.start})") from None
    cfg = _build(Config, data, src)
    cfg = dataclasses.replace(cfg, source=src)
    _check_consistency(cfg)
    return cfg


def default_config_path() -> Path:
    """The packaged ``default.toml`` (``hvtfc/configs/default.toml``; ``configs/default.toml`` links to it)."""
    return Path(str(packaged_config("default")))
