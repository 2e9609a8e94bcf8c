"""The package works with the compiler switched off (``NUMBA_DISABLE_JIT=1``), slowly.

The compiled kernels then run as plain Python; a failing compiler must never
hide a logic error, so a representative subset of the kernel tests (every
kernel against its array path, their fallbacks, the compiled trajectory
against the float loop) runs again in a subprocess with the switch set.
"""

import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]

_TESTS = (
    "test_atmosphere_ratios_and_slopes",
    "test_freestream_one_falls_back",
    "test_turn_one_falls_back",
    "test_pressure_and_slope_one",
    "test_trim_one_falls_back_when_untrimmable",
    "test_direct_point_full_raises",
    "test_tfc_values_one_falls_back",
    "test_tfc_derivatives_fall_back",
    "test_lookup_point_falls_back",
    "test_tfc_model_kernels_raise",
    "test_compiled_trajectory_equals_the_float_kernel_loop",
)
SELECTED = " or ".join(_TESTS)


def test_the_switch_turns_the_kernels_into_python_functions():
    code = "from hvtfc.kernels import tfc, trajectory; print(type(tfc.values_k).__name__, " \
           "type(trajectory.integrate_tfc_k).__name__)"
    env = dict(os.environ, NUMBA_DISABLE_JIT="1", PYTHONPATH=str(ROOT))
    out = subprocess.run([sys.executable, "-c", code], check=False, env=env, capture_output=True, text=True, timeout=120)
    assert out.stdout.split() == ["function", "function"], out.stderr


def test_kernel_tests_pass_without_the_compiler():
    env = dict(os.environ, NUMBA_DISABLE_JIT="1", PYTHONPATH=str(ROOT))
    proc = subprocess.run(
        [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-k", SELECTED,
         str(ROOT / "tests" / "kernels" / "test_kernels.py")],
        cwd=ROOT, env=env, check=False, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-2000:]
    assert " passed" in proc.stdout and "deselected" in proc.stdout


def test_the_solvers_compiled_loops_pass_without_the_compiler():
    """The OCP kernels as plain Python: the rollouts (also the ones whose steps and Jacobians the next
    iteration reuses, and the line search's linearised one), the array-path fallback, the exact second
    partials and OCP 3's T_max batch."""
    env = dict(os.environ, NUMBA_DISABLE_JIT="1", PYTHONPATH=str(ROOT))
    proc = subprocess.run(
        [sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-k", "rollout or cannot_finish or exact_second or t_max_batch",
         str(ROOT / "tests" / "ocp" / "test_compiled.py")],
        cwd=ROOT, env=env, check=False, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stdout[-3000:] + proc.stderr[-2000:]
    assert "8 passed" in proc.stdout, proc.stdout[-2000:]
