"""Benchmark of the allocators: microseconds per call, side by side.

Every allocator gets the same stream of demands, one ``allocate`` call per demand as in a
control loop, in one run of this script. The stream is a smooth, slowly varying demand (sums
of sinusoids with seeded random phases, sampled at 10 Hz like the paper's controller) whose
amplitude makes about half of the demands saturate a thruster. Three health states of the
paper's vehicle: healthy, T4 failed, and T4 + T1 failed (the paper's Case 2). The health
state is prepared before timing (as the simulation does once per fault).

Two timings per allocator: ``allocate`` alone (what a loop that reads only the thrusts pays;
result fields are computed on first access), and ``allocate`` plus reading every field
(voltages, achieved force, residual, saturation flags, status). Each is the best of
``--repeat`` passes over the stream (the cvxpy QP: one pass). The table also gives the largest
difference between the fast QP's and the cvxpy QP's thrusts on the stream.

Results are printed and written to ``docs/benchmarks/allocation.json`` and
``docs/benchmarks/allocation.rst`` (a table that ``docs/allocation.rst`` includes).

Usage::

    .venv/bin/python analysis/bench_allocation.py [--n 1000] [--repeat 5] [--no-write]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time
from pathlib import Path

import cvxpy
import daqp  # noqa: F401 - version below
import numpy as np

from auvctl import load_vehicle
from auvctl.allocation import ALLOCATOR_NAMES, ALLOCATORS, make_allocator
from auvctl.health import ThrusterHealth

ROOT = Path(__file__).resolve().parent.parent
OUT = ROOT / "docs" / "benchmarks"


def demand_stream(n: int, seed: int = 0) -> np.ndarray:
    """Smooth demands (n, 6) at 10 Hz: three sinusoids per DOF, K = 0 [N, N m]."""
    rng = np.random.default_rng(seed)
    t = np.arange(n) * 0.1
    amp = np.array([110.0, 110.0, 110.0, 0.0, 70.0, 140.0])
    taus = np.zeros((n, 6))
    for j in range(6):
        for period in (40.0, 13.0, 4.0):
            taus[:, j] += amp[j] / 3 * np.sin(2 * np.pi * t / period + rng.uniform(0, 2 * np.pi))
    return taus


def time_stream(alloc, taus, health, read_all: bool, repeat: int) -> tuple[float, list]:
    alloc.setup(health)
    best = np.inf
    results: list = []
    for _ in range(repeat):
        results = []
        t0 = time.perf_counter()
        if read_all:
            for tau in taus:
                r = alloc.allocate(tau, health)
                _ = (r.voltage, r.tau_achieved, r.residual, r.saturated, r.status)
                results.append(r)
        else:
            for tau in taus:
                results.append(alloc.allocate(tau, health))
        best = min(best, time.perf_counter() - t0)
    return best / len(taus) * 1e6, results


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n", type=int, default=1000, help="demands in the stream")
    ap.add_argument("--repeat", type=int, default=5, help="passes (best kept; qp: 1)")
    ap.add_argument("--no-write", action="store_true", help="print only")
    args = ap.parse_args()

    vehicle = load_vehicle("paper-auv")
    taus = demand_stream(args.n)
    states = {
        "healthy": ThrusterHealth.healthy(vehicle),
        "T4 failed": ThrusterHealth.from_failed(vehicle, ["T4"]),
        "T1, T4 failed": ThrusterHealth.from_failed(vehicle, ["T1", "T4"]),
    }
    allocators = {name: make_allocator(name, vehicle) for name in ALLOCATOR_NAMES
                  if ALLOCATORS[name].family in ("paper", "qp")}
    for a in allocators.values():  # warm up (first cvxpy solve compiles the problem)
        a.allocate(taus[0])
    rows = []
    for label, h in states.items():
        us, us_all, thrust = {}, {}, {}
        for name, alloc in allocators.items():
            rep = 1 if name == "qp" else args.repeat
            us[name], res = time_stream(alloc, taus, h, False, rep)
            us_all[name], _ = time_stream(alloc, taus, h, True, rep)
            thrust[name] = np.array([r.thrust for r in res])
        saturating = float(np.mean([r.saturated.any() for r in
                                    (allocators["pinv"].allocate(t, h) for t in taus)]))
        diff = float(np.max(np.abs(thrust["fast-qp"] - thrust["qp"])))
        for name in allocators:
            rows.append({
                "health": label, "method": name, "us_per_call": us[name],
                "us_per_call_all_fields": us_all[name],
                "vs_pinv": us[name] / us["pinv"], "qp_over_this": us["qp"] / us[name],
                "pinv_saturating_share": saturating,
                "max_fast_vs_cvxpy_N": diff,
            })
    info = {
        "machine": f"{os.cpu_count()} cores, {platform.processor() or platform.machine()}",
        "python": platform.python_version(), "numpy": np.__version__,
        "cvxpy": cvxpy.__version__, "daqp": _version("daqp"), "clarabel": _version("clarabel"),
        "n_demands": args.n, "repeat": args.repeat,
    }
    for r in rows:
        print(f"{r['health']:>14} {r['method']:>12}: {r['us_per_call']:9.2f} us/call "
              f"({r['us_per_call_all_fields']:9.2f} with all fields), x{r['vs_pinv']:.2f} of "
              f"pinv, cvxpy/this = {r['qp_over_this']:.0f}")
    print("max |fast-qp - qp| [N]:", {r["health"]: r["max_fast_vs_cvxpy_N"] for r in rows
                                      if r["method"] == "qp"})
    if args.no_write:
        return
    OUT.mkdir(parents=True, exist_ok=True)
    (OUT / "allocation.json").write_text(json.dumps({"info": info, "rows": rows}, indent=2)
                                         + "\n")
    (OUT / "allocation.rst").write_text(_rst(rows, info))
    print(f"wrote {OUT / 'allocation.json'} and {OUT / 'allocation.rst'}")


def _version(mod: str) -> str:
    from importlib.metadata import version

    return version(mod)


def _rst(rows: list[dict], info: dict) -> str:
    head = ["health", "method", "us per call", "us per call, all fields", "x pinv",
            "cvxpy QP / this", "max abs(fast - cvxpy) [N]"]
    lines = [
        ".. Generated by analysis/bench_allocation.py; do not edit.",
        "",
        f".. list-table:: {info['n_demands']} demands per health state, paper AUV, on "
        f"{info['machine']}; Python {info['python']}, numpy {info['numpy']}, cvxpy "
        f"{info['cvxpy']}, Clarabel {info['clarabel']}, DAQP {info['daqp']}",
        "   :header-rows: 1",
        "",
        "   * - " + "\n     - ".join(head),
    ]
    for r in rows:
        diff = f"{r['max_fast_vs_cvxpy_N']:.1e}" if r["method"] == "fast-qp" else ""
        cells = [r["health"], f"``{r['method']}``", f"{r['us_per_call']:.1f}",
                 f"{r['us_per_call_all_fields']:.1f}", f"{r['vs_pinv']:.2f}",
                 f"{r['qp_over_this']:.0f}", diff]
        lines.append("   * - " + "\n     - ".join(cells))
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    main()
