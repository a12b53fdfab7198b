"""``auvctl attainable``: the attainable set in (X, Y, N), healthy against faulty."""

from __future__ import annotations

import argparse

from ._common import (
    add_failed_argument,
    add_out_argument,
    add_problem_argument,
    add_vehicle_argument,
    allocation_target,
    failed_text,
    prepare_out_dir,
    print_json,
    print_written,
    terminal_width,
)
from .allocate import parse_failed


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "attainable",
        help="3-D figure of the horizontal attainable set (X, Y, N), healthy vs faulty",
        description="Draw the attainable set of forces projected on (X, Y, N) for the healthy "
        "vehicle and for a fault, with demand points (sampled from the healthy set; green if "
        "the faulty vehicle can still produce them), and print the attainable-set metrics. "
        "With --problem, the metrics of a raw allocation problem (in its rows and unit; "
        "metrics.json only: the (X, Y, N) figure needs a vehicle's rows).",
    )
    add_vehicle_argument(p)
    add_problem_argument(p)
    add_failed_argument(p)
    p.add_argument("--demands", type=int, default=60, metavar="N",
                   help="demand points to draw (default 60)")
    p.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    add_out_argument(p, "out/attainable")
    p.add_argument("--json", action="store_true", help="print the metrics as JSON")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    import numpy as np

    from ..allocation_analysis.attainable import attainable_metrics
    from ..allocation_analysis.comparison import attainable_demands
    from ..plotting._style import save_figure
    from ..plotting.allocation import attainable_set_plot

    vehicle, raw = allocation_target(args)
    health = parse_failed(vehicle, failed_text(args))
    stem = "attainable_xyn"
    demands = attainable_demands(vehicle, args.demands, seed=args.seed)  # checks both first
    figure = [] if raw else [f"{stem}.png", f"{stem}.svg"]
    out = prepare_out_dir(args.out, [*figure, "metrics.json"], args.overwrite)
    paths = []
    if not raw:
        demands[:, [2, 3, 4]] = 0.0  # horizontal demands, drawn in (X, Y, N)
        ax = attainable_set_plot(vehicle, health, demands if len(demands) else None)
        paths = save_figure(ax.figure, out / stem)
    m = attainable_metrics(vehicle, health, seed=args.seed)
    names = vehicle.names if raw else vehicle.thruster_names
    summary = {"problem" if raw else "vehicle": vehicle.name,
               "health": health.describe(names),
               **_with_units(m.to_dict()),
               "files": [str(p) for p in paths] + [str(out / "metrics.json")]}
    import json

    from .._files import write_text
    from ._common import to_jsonable

    write_text(out / "metrics.json", json.dumps(to_jsonable(summary), indent=2) + "\n")
    if args.json:
        print_json(summary)
        return 0
    import textwrap

    for line in (
            f"{vehicle.name}, {summary['health']}: rank {m.rank}/{m.healthy_rank}, relative "
            f"volume {m.relative_volume:.4g}"
            + ("" if raw else f" (X, Y, N projection {m.relative_volume_xyn:.4g})") + ", "
            f"ball radius {m.ball_radius:.4g} (DOF-scaled), clipped pinv meets "
            f"{100 * m.pinv_share:.1f} % +- {100 * m.pinv_share_se:.1f} % of the set",
            ("largest value along each row "
             f"[{', '.join(vehicle.dof_names)}] [{vehicle.unit}]: " if raw else
             "largest force/moment along each axis [N, N, N, N m, N m, N m]: ")
            + " ".join(f"{x:.4g}" for x in np.asarray(m.max_along_axis))):
        print(textwrap.fill(line, terminal_width(), subsequent_indent="  "))
    print_written(summary["files"])
    return 0


def _with_units(metrics: dict) -> dict:
    """``max_X`` .. ``max_N`` as ``max_X_N`` .. ``max_N_Nm`` (the JSON keys carry units)."""
    units = {"X": "N", "Y": "N", "Z": "N", "K": "Nm", "M": "Nm", "N": "Nm"}
    return {(f"{k}_{units[k[4:]]}" if k.startswith("max_") and k[4:] in units else k): v
            for k, v in metrics.items()}
