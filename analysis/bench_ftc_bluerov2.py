"""The fault-tolerance strategies on the BlueROV2 Heavy where a fault couples the heading
to the force.

For every pair of failed horizontal thrusters of the BlueROV2 Heavy whose remaining two
tie the yaw moment to the horizontal force (rank 2 of the ``X, Y, N`` rows of ``B`` with
``c_N != 0``: T1+T2, T1+T3, T2+T4, T3+T4), the built-in ``bluerov2-mission`` is flown with
the faults at 30 s (as in the ``fault-map-bluerov2`` campaign) by each strategy of
:data:`STRATEGY_NAMES`, and judged by the one success criterion with the BlueROV2's
thresholds (:data:`auvctl.success.BLUEROV2`): the largest cross-track error, the final
error, the largest ``|heading - the strategy's command|`` from 60 s after the faults (the
fault-aware guidance's command without its rate feed-forward,
:func:`auvctl.success.heading_command`), and the offset test (median heading change over
160-200 s after a +0.15 rad offset of the command from 90 s, the same less the change of
the strategy's own command -- the criterion's measure -- and the offset run's cross-track
error).

Results are printed and written to ``docs/benchmarks/ftc_bluerov2.json`` and
``docs/benchmarks/ftc_bluerov2.rst`` (a table that ``docs/fault_tolerance.rst`` includes).
32 runs of 200 s (16 and their offset twins).

Usage::

    .venv/bin/python analysis/bench_ftc_bluerov2.py [--no-write] [--strategies NAME ...]

``--strategies`` re-runs only those strategies and keeps the other rows of the JSON file.
"""

from __future__ import annotations

import argparse
import itertools
import json
from dataclasses import replace
from pathlib import Path

import numpy as np

from auvctl._files import write_text
from auvctl.faults import FaultSchedule, ThrusterFault
from auvctl.guidance.coupling import horizontal_coupling
from auvctl.scenario import load_scenario
from auvctl.strategy import get_strategy
from auvctl.success import BLUEROV2, heading_command, judge, run_offset
from auvctl.vehicle import configuration_matrix

ROOT = Path(__file__).resolve().parents[1]
FAULT_TIME = 30.0  # [s], as fault-map-bluerov2
STRATEGY_NAMES = ("fault-aware", "position-first", "prioritized-qp", "reconfigurable-lqr")


def coupled_pairs(vehicle) -> list[tuple[int, int]]:
    """Pairs of failed thrusters after which the rest tie N to (X, Y) (rank 2, c_N != 0)."""
    B = configuration_matrix(vehicle.thrusters)
    out = []
    for pair in itertools.combinations(range(vehicle.n_thrusters), 2):
        w = np.ones(vehicle.n_thrusters, bool)
        w[list(pair)] = False
        hc = horizontal_coupling(B, w)
        if hc.rank == 2 and abs(hc.c[2]) > 1e-9:
            out.append(pair)
    return out


def with_strategy(sc, name):
    """The scenario flown with a strategy (as a campaign applies it)."""
    st = get_strategy(name)
    return replace(
        sc, allocator=st.allocator["name"],
        allocator_options={k: v for k, v in st.allocator.items() if k != "name"},
        guidance=st.guidance["name"],
        guidance_options={k: v for k, v in st.guidance.items() if k != "name"},
        controller=st.controller["name"],
        controller_options={k: v for k, v in st.controller.items() if k != "name"})


def case(pair: tuple[int, int], strategy: str) -> dict:
    """Fly one fault pair with one strategy and judge it."""
    base = load_scenario("bluerov2-mission")
    faults = FaultSchedule(tuple(ThrusterFault(i, FAULT_TIME) for i in pair))
    sc = with_strategy(replace(base, faults=faults), strategy)
    guidance = sc.make_guidance()
    r = sc.run(guidance=guidance)
    command = heading_command(r, guidance)
    onsets = [FAULT_TIME] * len(pair)
    verdict = judge(r, BLUEROV2, onsets, command=command)
    if verdict.path_kept and r.completed:
        verdict = judge(r, BLUEROV2, onsets, run_offset(sc, r, FAULT_TIME, command),
                        command=command)
    off = verdict.offset
    names = base.vehicle.thruster_names
    return {"fault_set": "+".join(names[i] for i in pair), "strategy": strategy,
            "max_cross_track_m": verdict.max_cross_track, "final_error_m": verdict.final_error,
            "heading_from_command_rad": verdict.heading_deviation,
            "offset_change_rad": None if off is None else off.median_change,
            "offset_follow_rad": None if off is None else off.median_follow,
            "offset_cross_track_m": None if off is None else off.max_cross_track,
            "outcome": verdict.label}


def _f(v, fmt):
    return "--" if v is None or not np.isfinite(v) else format(v, fmt)


def main(argv: list[str] | None = None) -> int:
    """Run the table and write it (unless ``--no-write``)."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--no-write", action="store_true", help="print only")
    ap.add_argument("--strategies", nargs="+", choices=STRATEGY_NAMES, default=None,
                    help="re-run only these (the other rows are read from the JSON file)")
    args = ap.parse_args(argv)
    vehicle = load_scenario("bluerov2-mission").vehicle
    bench = ROOT / "docs" / "benchmarks"
    kept = {}
    if args.strategies is not None:
        kept = {(r["fault_set"], r["strategy"]): r for r in json.loads(
            (bench / "ftc_bluerov2.json").read_text())["rows"]}
    names = vehicle.thruster_names
    rows = []
    for pair in coupled_pairs(vehicle):
        for strategy in STRATEGY_NAMES:
            key = ("+".join(names[i] for i in pair), strategy)
            if args.strategies is not None and strategy not in args.strategies:
                rows.append(kept[key])
                continue
            row = case(pair, strategy)
            rows.append(row)
            print(f"{row['fault_set']:6s} {strategy:20s} xte {row['max_cross_track_m']:.3f} m "
                  f"final {row['final_error_m']:.3g} m  "
                  f"heading {row['heading_from_command_rad']:.3f}"
                  f" rad  offset {row['offset_change_rad']} (follows {row['offset_follow_rad']})"
                  f"  {row['outcome']}", flush=True)
    lines = [".. list-table:: ``bluerov2-mission``, two horizontal thrusters failed at 30 s "
             "(``analysis/bench_ftc_bluerov2.py``)", "   :header-rows: 1", "",
             "   * - failed", "     - strategy", "     - max cross-track [m]",
             "     - final error [m]", "     - max \\|ψ − its command\\| from 90 s [rad]",
             "     - offset test: heading change [rad]",
             "     - offset test: change less its command's [rad]",
             "     - offset run cross-track [m]",
             "     - outcome"]
    for row in rows:
        lines += [f"   * - {row['fault_set']}", f"     - {row['strategy']}",
                  f"     - {_f(row['max_cross_track_m'], '.3f')}",
                  f"     - {_f(row['final_error_m'], '.3g')}",
                  f"     - {_f(row['heading_from_command_rad'], '.3f')}",
                  f"     - {_f(row['offset_change_rad'], '.3f')}",
                  f"     - {_f(row.get('offset_follow_rad'), '.3f')}",
                  f"     - {_f(row['offset_cross_track_m'], '.3f')}",
                  f"     - {row['outcome']}"]
    if not args.no_write:
        write_text(bench / "ftc_bluerov2.rst", "\n".join(lines) + "\n")
        write_text(bench / "ftc_bluerov2.json", json.dumps(
            {"command": "python analysis/bench_ftc_bluerov2.py", "rows": rows},
            indent=2) + "\n")
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
