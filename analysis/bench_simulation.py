"""Benchmark of the closed-loop simulation: speed and step-size independence.

Runs the paper's Case 2 (500 s, T4 fails at 100 s and T1 at 200 s) at the default control
rate (10 Hz) with each allocator, best of ``--repeat`` runs, and reports the wall time, the
real-time factor and the time per control step. Then it halves the integration step and
reports how much the positions move, and (with ``--ivp``) compares the whole mission with
the ``solve_ivp`` reference integrator (about a minute).

Results are printed and written to ``docs/benchmarks/simulation.json`` and
``docs/benchmarks/simulation.rst`` (a table that ``docs/simulation.rst`` includes).

Usage::

    .venv/bin/python analysis/bench_simulation.py [--repeat 3] [--ivp] [--no-write]
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import time
from pathlib import Path

import numpy as np
import scipy

from auvctl.scenario import load_scenario
from auvctl.simulation import SimulationOptions

ROOT = Path(__file__).resolve().parent.parent
OUT = ROOT / "docs" / "benchmarks"
ALLOCATORS = ("pinv", "closed-form", "fast-qp", "qp")


def _time_run(scenario, allocator, repeat):
    best = None
    result = None
    for _ in range(repeat):
        t0 = time.perf_counter()
        result = scenario.run(allocator=allocator)
        wall = time.perf_counter() - t0
        best = wall if best is None else min(best, wall)
    return best, result


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=3, help="runs per allocator (best is kept)")
    ap.add_argument("--ivp", action="store_true", help="also compare with solve_ivp (slow)")
    ap.add_argument("--no-write", action="store_true", help="print only")
    args = ap.parse_args()

    case2 = load_scenario("paper-case2")
    steps = int(round(case2.duration * case2.options.control_rate))
    rows = []
    results = {}
    for name in ALLOCATORS:
        scen = load_scenario("paper-case2", [f"allocator.name={name}"])
        alloc = scen.make_allocator()
        repeat = 1 if name == "qp" else args.repeat
        wall, res = _time_run(scen, alloc, repeat)
        results[name] = res
        timed = res.solve_time[np.isfinite(res.solve_time)]  # NaN: allocated in compiled code
        alloc_time = float(np.sum(timed)) if timed.size else math.nan
        rows.append({
            "allocator": name, "wall_time_s": wall,
            "real_time_factor": case2.duration / wall,
            "per_control_step_us": 1e6 * wall / steps,
            "allocation_share": alloc_time / res.wall_time_s if timed.size else None,
            "runs": repeat,
        })
        print(f"Case 2, {name:11s}: {wall:6.3f} s wall, real-time factor "
              f"{case2.duration / wall:6.0f}, {1e6 * wall / steps:6.1f} us per control step "
              + (f"({100 * alloc_time / res.wall_time_s:.0f} % of it reported by the "
                 "allocator as its solve time)" if timed.size else "(allocation compiled)"))

    # Step halving on the whole mission: 0.05 s -> 0.025 s vehicle step.
    fine = load_scenario("paper-case2", ["simulation.substeps=4"]).run()
    base = results["pinv"]
    d_pos = float(np.max(np.abs(base.eta[:, :3] - fine.eta[:, :3])))
    d_ang = float(np.max(np.abs(base.eta[:, 3:] - fine.eta[:, 3:])))
    print(f"step halving (substeps 2 -> 4): max |position change| {d_pos:.3g} m, "
          f"max |angle change| {d_ang:.3g} rad over 500 s")
    record = {
        "scenario": "paper-case2", "duration_s": case2.duration,
        "control_rate_hz": case2.options.control_rate, "control_steps": steps,
        "substeps": case2.options.substeps,
        "machine": {"platform": platform.platform(), "processor": platform.processor(),
                    "cpu_count": os.cpu_count(), "python": platform.python_version(),
                    "numpy": np.__version__, "scipy": scipy.__version__},
        "runs": rows,
        "step_halving": {"max_position_change_m": d_pos, "max_angle_change_rad": d_ang},
    }
    if args.ivp:
        t0 = time.perf_counter()
        ref = load_scenario("paper-case2", ["simulation.integrator=solve_ivp"]).run()
        wall = time.perf_counter() - t0
        e_pos = float(np.max(np.abs(base.eta[:, :3] - ref.eta[:, :3])))
        e_ang = float(np.max(np.abs(base.eta[:, 3:] - ref.eta[:, 3:])))
        print(f"solve_ivp (DOP853, rtol = atol = {SimulationOptions().rtol:g}): {wall:.1f} s "
              f"wall; max |position difference| {e_pos:.3g} m, |angle| {e_ang:.3g} rad")
        record["solve_ivp"] = {"wall_time_s": wall, "max_position_difference_m": e_pos,
                               "max_angle_difference_rad": e_ang,
                               "rtol": SimulationOptions().rtol,
                               "atol": SimulationOptions().atol}
    if args.no_write:
        return
    OUT.mkdir(parents=True, exist_ok=True)
    (OUT / "simulation.json").write_text(json.dumps(record, indent=2) + "\n")
    lines = [
        ".. Generated by analysis/bench_simulation.py; do not edit.",
        "",
        ".. list-table:: Case 2 (500 s, 10 Hz control, 5000 steps) on "
        f"{record['machine']['cpu_count']} cores, Python {record['machine']['python']}, "
        f"numpy {record['machine']['numpy']}",
        "   :header-rows: 1",
        "",
        "   * - allocator",
        "     - wall time [s]",
        "     - real-time factor",
        "     - per control step [us]",
        "     - allocator's reported solve time (share of wall)",
    ]
    for r in rows:
        lines += [f"   * - ``{r['allocator']}``", f"     - {r['wall_time_s']:.2f}",
                  f"     - {r['real_time_factor']:.0f}", f"     - {r['per_control_step_us']:.0f}",
                  f"     - {100 * r['allocation_share']:.0f} %"
                  if r["allocation_share"] is not None else "     - compiled"]
    lines += ["", f"Halving the vehicle step (``substeps`` 2 to 4) moves the positions by at "
              f"most {d_pos:.2g} m and the angles by {d_ang:.2g} rad over the 500 s mission."]
    if "solve_ivp" in record:
        s = record["solve_ivp"]
        lines += ["", f"Against ``solve_ivp`` (DOP853, rtol = atol = {s['rtol']:g}) over the "
                  f"whole mission: positions within {s['max_position_difference_m']:.2g} m, "
                  f"angles within {s['max_angle_difference_rad']:.2g} rad "
                  f"({s['wall_time_s']:.0f} s wall for the reference)."]
    (OUT / "simulation.rst").write_text("\n".join(lines) + "\n")
    print(f"wrote {OUT / 'simulation.json'} and {OUT / 'simulation.rst'}")


if __name__ == "__main__":
    main()
