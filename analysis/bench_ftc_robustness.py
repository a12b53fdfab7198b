"""Robustness of the fault-aware strategy to a wrong guidance model (paper Case 2).

Runs ``paper-case2-ftc`` with the guidance's model exact, with its surge, sway and yaw
damping each 30 % too low or too high (the eight corners), and with all its added mass 30 %
too low or too high; the plant is unchanged. For each run: the largest cross-track error
over the whole mission, the final position error, and the largest ``|heading - command|``
from 60 s after the second fault (260 s) on, at every instant and with the 60 s after each
course change of the path left out (264, 297 and 380 s).

Results are printed and written to ``docs/benchmarks/ftc_robustness.json`` and
``docs/benchmarks/ftc_robustness.rst`` (a table that ``docs/fault_tolerance.rst``
includes). Eleven 500 s runs, about a minute each on a loaded 2-core machine.
``--turn-adaptation-gain 60 --stem ftc_robustness_adapted`` gives the table with the
adaptation of the planned turn switched on (``docs/benchmarks/ftc_robustness_adapted.*``;
off in the strategy as shipped, see ``docs/fault_tolerance.rst``).

Usage::

    .venv/bin/python analysis/bench_ftc_robustness.py [--no-write]
        [--turn-adaptation-gain G] [--stem NAME]
"""

from __future__ import annotations

import argparse
import itertools
import json
from pathlib import Path

import numpy as np

from auvctl._files import write_text
from auvctl.kinematics import wrap_angle
from auvctl.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1]
GOAL = np.array([-5.0, 5.0, 0.0])  # last waypoint of the paper's path, NED [m]
T_FROM = 260.0                     # 60 s after T1 fails [s]


def course_changes(sc) -> list[float]:
    """Times [s] at which the reference reaches a waypoint where the course changes, after
    the second fault (waypoints 4, 5, 6 of the paper's path: 263.9, 297.2, 380.5 s)."""
    wp, path = sc.path.waypoints, sc.path
    arrive = path.start_time + np.cumsum(np.linalg.norm(np.diff(wp, axis=0), axis=1)
                                         / path.speed + path.holds[:-1])
    return [float(t) for t in arrive[:-1] if t > 200.0]


def case_metrics(overrides: list[str]) -> dict[str, float]:
    """Run ``paper-case2-ftc`` with ``overrides`` and measure it."""
    sc = load_scenario("paper-case2-ftc", overrides)
    guidance = sc.make_guidance()
    r = sc.run(guidance=guidance)
    hist = guidance.command_history()
    t = r.t
    command = np.interp(t, hist[:, 0], hist[:, 1])
    err = np.abs(wrap_angle(r.eta[:, 5] - command))
    after = t >= T_FROM
    settled = after.copy()
    for tc in course_changes(sc):
        settled &= ~((t >= tc) & (t < tc + 60.0))
    m = r.metrics()
    return {"max_cross_track_m": float(m["max_cross_track_m"]),
            "final_error_m": float(np.linalg.norm(r.eta[-1, :3] - GOAL)),
            "max_heading_error_rad": float(err[after].max()),
            "settled_heading_error_rad": float(err[settled].max())}


def cases(extra: list[str] | None = None) -> list[tuple[str, list[str]]]:
    """(label, overrides) of every run, each with ``extra`` overrides added."""
    out: list[tuple[str, list[str]]] = [("exact", [])]
    for fu, fv, fr in itertools.product((0.7, 1.3), repeat=3):
        scale = [fu, fv, 1.0, 1.0, 1.0, fr]
        out.append((f"damping surge x{fu}, sway x{fv}, yaw x{fr}",
                    [f"guidance.damping_scale={scale}"]))
    for f in (0.7, 1.3):
        out.append((f"added mass x{f}", [f"guidance.added_mass_scale={[f] * 6}"]))
    return [(label, overrides + list(extra or [])) for label, overrides in out]


def main(argv: list[str] | None = None) -> int:
    """Run the table and write it (unless ``--no-write``)."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--no-write", action="store_true", help="print only")
    ap.add_argument("--turn-adaptation-gain", type=float, default=None,
                    help="guidance.turn_adaptation_gain of every run (default: the "
                         "guidance's own)")
    ap.add_argument("--stem", default="ftc_robustness",
                    help="file name of the outputs in docs/benchmarks (no suffix)")
    args = ap.parse_args(argv)
    extra = ([] if args.turn_adaptation_gain is None
             else [f"guidance.turn_adaptation_gain={args.turn_adaptation_gain}"])
    rows = []
    for label, overrides in cases(extra):
        res = case_metrics(overrides)
        rows.append({"model": label, **res})
        print(f"{label:40s} xte {res['max_cross_track_m']:.4f} m  final "
              f"{res['final_error_m']:.1e} m  heading {res['max_heading_error_rad']:.4f} / "
              f"{res['settled_heading_error_rad']:.4f} rad", flush=True)
    command = "python analysis/bench_ftc_robustness.py"
    if args.turn_adaptation_gain is not None:
        command += f" --turn-adaptation-gain {args.turn_adaptation_gain:g}"
    if args.stem != "ftc_robustness":
        command += f" --stem {args.stem}"
    lines = [".. list-table:: ``paper-case2-ftc`` with the guidance model wrong "
             f"(``{command}``)", "   :header-rows: 1", "",
             "   * - guidance model", "     - max cross-track [m]", "     - final error [m]",
             "     - max \\|ψ − command\\| from 260 s [rad]",
             "     - the same, 60 s after course changes left out [rad]"]
    for row in rows:
        lines += [f"   * - {row['model']}", f"     - {row['max_cross_track_m']:.3f}",
                  f"     - {row['final_error_m']:.1e}",
                  f"     - {row['max_heading_error_rad']:.3f}",
                  f"     - {row['settled_heading_error_rad']:.3f}"]
    if not args.no_write:
        bench = ROOT / "docs" / "benchmarks"
        write_text(bench / f"{args.stem}.rst", "\n".join(lines) + "\n")
        write_text(bench / f"{args.stem}.json", json.dumps(
            {"command": command, "rows": rows}, indent=2) + "\n")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
