"""``auvctl faults``: the fault-case table (every subset of failed thrusters)."""

from __future__ import annotations

import argparse

from ._common import (
    add_format_arguments,
    add_problem_argument,
    add_vehicle_argument,
    allocation_target,
    check_out_file,
    output_format,
    print_json,
    print_tables,
    table_json,
    terminal_width,
)


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "faults",
        help="table of every subset of failed thrusters: rank, lost/coupled DOFs, closed "
             "form, attainable set",
        description="For every subset of failed thrusters (2^m rows, 64 for the paper's "
        "vehicle): the rank of the remaining B, the lost and coupled DOFs, which of the "
        "paper's closed forms applies, and the attainable-set metrics (volume relative to the "
        "healthy vehicle, largest force/moment along each axis, ball radius, share met by the "
        "clipped pseudo-inverse). With --problem, the same for a raw allocation problem "
        "(its rows and unit).",
    )
    add_vehicle_argument(p, positional=True)
    add_problem_argument(p)
    p.add_argument("--samples", type=int, default=1000, metavar="N",
                   help="Monte Carlo samples per case for the pseudo-inverse share "
                        "(default 1000; 0 skips it)")
    p.add_argument("--seed", type=int, default=0, help="random seed (default 0)")
    p.add_argument("--csv", metavar="FILE", default=None, help="also write the table as CSV")
    p.add_argument("--overwrite", action="store_true",
                   help="replace the --csv file if it exists (otherwise the command refuses)")
    add_format_arguments(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from ..allocation_analysis.fault_table import fault_case_table
    from ..exceptions import InputError
    fmt = output_format(args)
    if args.samples < 0:
        raise InputError(f"--samples: expected a count >= 0, got {args.samples}")
    if args.csv:
        check_out_file(args.csv, args.overwrite)
    target, raw = allocation_target(args)
    table = fault_case_table(target, n_samples=args.samples, seed=args.seed)
    if args.csv:
        table.to_csv(args.csv)
    if fmt == "json":
        print_json({"problem" if raw else "vehicle": target.name, **table_json(table)})
        return 0
    print_tables([table], fmt, terminal_width(args))
    return 0
