"""Run every benchmark module, print one table and write artifacts/bench.json.

Each ``benchmarks/bench_*.py`` exposes ``run(cfg) -> list[dict]`` with rows
``name, median_s, baseline, baseline_median_s, ratio, target_s``. A module
that fails is reported as a failed row; the others still run.
"""

from __future__ import annotations

import argparse
import importlib
import json
import pkgutil
import sys
import traceback
from pathlib import Path

from rich.console import Console
from rich.table import Table

import benchmarks
from benchmarks.common import default_cfg


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="python -m benchmarks", description=__doc__)
    ap.add_argument("--only", help="comma-separated module names (e.g. bench_physics)")
    ap.add_argument("--artifacts", default="artifacts", help="folder for bench.json and surrogate artifacts")
    ap.add_argument("--quick", action="store_true", help="fewer repeats")
    args = ap.parse_args(argv)
    cfg = default_cfg()
    names = sorted(m.name for m in pkgutil.iter_modules(benchmarks.__path__) if m.name.startswith("bench_"))
    if args.only:
        names = [n for n in names if n in args.only.split(",")]
    rows, failed = [], 0
    console = Console(width=160)
    for name in names:
        console.print(f"[bold]running {name}[/bold]")
        try:
            mod = importlib.import_module(f"benchmarks.{name}")
            rows += mod.run(cfg=cfg, quick=args.quick, artifacts=Path(args.artifacts))
        except Exception as exc:  # noqa: BLE001  (report the failure and keep going)
            failed += 1
            traceback.print_exc()
            rows.append({"name": f"{name} FAILED: {exc}", "median_s": None, "baseline": None,
                         "baseline_median_s": None, "ratio": None, "target_s": None})
    t = Table(title="hvtfc benchmarks (median of repeats; ratio = baseline / ours)")
    for c in ("benchmark", "median", "target", "met", "baseline", "baseline median", "ratio"):
        t.add_column(c, justify="right" if c != "benchmark" else "left")
    for r in rows:
        med, tgt = r["median_s"], r["target_s"]
        met = "—" if med is None or tgt is None else ("yes" if med <= tgt else "NO")
        t.add_row(
            r["name"], _fmt(med), _fmt(tgt), met, str(r["baseline"] or "—"),
            _fmt(r["baseline_median_s"]), "—" if r["ratio"] is None else f"{r['ratio']:.1f}×",
        )
    console.print(t)
    out = Path(args.artifacts) / "bench.json"
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_suffix(".json.tmp")
    tmp.write_text(json.dumps(rows, indent=2) + "\n")
    tmp.replace(out)
    console.print(f"wrote {out}")
    return 1 if failed else 0


def _fmt(s):
    if s is None:
        return "—"
    return f"{s * 1e3:.3g} ms" if s < 1 else f"{s:.3g} s"


if __name__ == "__main__":
    sys.exit(main())
