"""``auvctl report``: run every study and write the HTML report (the main job)."""

from __future__ import annotations

import argparse
import sys

from ._common import add_out_argument, prepare_out_dir


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "report",
        help="reproduce the paper and our comparisons as an HTML report",
        description="Run every study (thruster tests, linear analysis, allocation, the "
        "paper's Cases 1 and 2, fault cases, detection, campaigns) and write the HTML "
        "report into the folder OUT: OUT/index.html with captioned figures and tables, "
        "and one subfolder per study with its figures (PNG, SVG) and tables (CSV, "
        "Markdown). The folder is self-contained: it links only to its own files and "
        "opens offline once copied anywhere.",
    )
    add_out_argument(p, "out/report")
    p.add_argument("--quick", action="store_true",
                   help="short version of every study (for CI)")
    p.add_argument("--only", metavar="STUDY", action="append",
                   help="run only this study (repeatable); see --list")
    p.add_argument("--list", action="store_true", help="list the studies and exit")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    from ..exceptions import InputError
    from ..report import build_report
    from ..studies import STUDIES

    if args.list:
        for key in STUDIES:
            print(key)
        return 0
    keys = args.only or list(STUDIES)
    unknown = [k for k in keys if k not in STUDIES]
    if unknown:
        raise InputError(f"unknown study {unknown[0]!r}; known: {', '.join(STUDIES)}")
    out = prepare_out_dir(args.out, ["index.html"], args.overwrite)
    bar = tqdm(total=len(keys), desc="report", unit="study", file=sys.stderr,
               disable=None)

    def progress(key: str) -> None:
        bar.set_postfix_str(f"{key} done")
        bar.update(1)

    outcome = build_report(out, quick=args.quick, studies=keys, progress=progress)
    bar.close()
    print(f"wrote {outcome.index} ({len(outcome.results)} studies, "
          f"{outcome.wall_time_s:.0f} s)")
    if outcome.failures:
        for key, message in outcome.failures.items():
            print(f"auvctl report: study {key} failed: {message}", file=sys.stderr)
        return 1
    return 0
