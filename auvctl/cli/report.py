"""``auvctl report``: run every study and write the HTML report (the main job)."""

from __future__ import annotations

import argparse
import os
import sys
import time
from typing import TextIO

from ._common import add_out_argument, known_name, prepare_out_dir

#: Least time between two progress lines of one study when stderr is not a terminal [s].
LINE_INTERVAL_S = 3.0


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "report",
        help="reproduce the paper and our comparisons as an HTML report",
        description="Run every study (thruster tests, linear analysis, allocation, the "
        "paper's Cases 1 and 2, fault cases, detection, campaigns) and write the HTML "
        "report into the folder OUT: OUT/index.html with captioned figures and tables, "
        "and one subfolder per study with its figures (PNG, SVG) and tables (CSV, "
        "Markdown). The folder is self-contained: it links only to its own files and "
        "opens offline once copied anywhere. Progress (the running study and its runs or "
        "cases) goes to stderr: a bar on a terminal, one line every few seconds otherwise "
        "(a log file).",
    )
    add_out_argument(p, "out/report")
    p.add_argument("--quick", action="store_true",
                   help="short version of every study (for CI)")
    p.add_argument("--only", metavar="STUDY", action="append",
                   help="run only this study (repeatable; e.g. paper-cases); see --list")
    p.add_argument("--list", action="store_true",
                   help="list the studies and exit (as 'auvctl list studies')")
    p.add_argument("--workers", type=int, metavar="N", default=None,
                   help="studies run at once, each in its own process (default: one per "
                        "CPU; 1 runs them one after the other in this process)")
    p.set_defaults(func=run)


def study_name(key: str) -> str:
    """A study's name as the command line writes it: its key with hyphens
    (``paper_cases`` -> ``paper-cases``)."""
    return key.replace("_", "-")


def study_key(name: str) -> str:
    """The key (module name) of a study named ``name`` (:func:`study_name`'s inverse)."""
    return name.replace("-", "_")


class _Timed:
    """Each study's wall time, from its start (``step(key, "started")``) to its end
    (``done(key)``), as the report sees them."""

    def __init__(self) -> None:
        self.started: dict[str, float] = {}
        self.seconds: dict[str, float] = {}

    def mark(self, key: str, message: str | None) -> None:
        now = time.perf_counter()
        if message == "started":
            self.started[key] = now
        elif message is None and key in self.started:
            self.seconds[key] = now - self.started[key]

    def summary(self, keys: list[str]) -> str:
        """``"thruster 12 s, linear 40 s, ..."`` in report order (studies that ran)."""
        return ", ".join(f"{study_name(k)} {self.seconds[k]:.0f} s" for k in keys
                         if k in self.seconds)


class _Lines(_Timed):
    """Progress as plain lines (for a log file): each study's start and end, and its inner
    progress at most every :data:`LINE_INTERVAL_S` seconds."""

    def __init__(self, keys: list[str], stream: TextIO) -> None:
        super().__init__()
        self.keys = keys
        self.stream = stream
        self.t0 = time.perf_counter()
        self.last: dict[str, float] = {}

    def _line(self, key: str, text: str) -> None:
        now = time.perf_counter()
        i = self.keys.index(key) + 1 if key in self.keys else 0
        print(f"report [{i}/{len(self.keys)}] {study_name(key)} "
              f"({now - self.started.get(key, now):.0f} s; {now - self.t0:.0f} s in all): "
              f"{text}", file=self.stream, flush=True)
        self.last[key] = now

    def step(self, key: str, message: str) -> None:
        self.mark(key, message)
        if message == "started":
            self._line(key, "started")
        elif time.perf_counter() - self.last.get(key, 0.0) >= LINE_INTERVAL_S:
            self._line(key, message)

    def done(self, key: str) -> None:
        self.mark(key, None)
        self._line(key, "done")

    def close(self) -> None:
        pass


class _Bar(_Timed):
    """Progress as a bar over the studies, its label the running study and its message."""

    def __init__(self, keys: list[str], stream: TextIO) -> None:
        from tqdm import tqdm

        super().__init__()
        self.bar = tqdm(total=len(keys), desc="report", unit="study", file=stream)

    def step(self, key: str, message: str) -> None:
        self.mark(key, message)
        self.bar.set_postfix_str(f"{study_name(key)}: {message}", refresh=True)

    def done(self, key: str) -> None:
        self.mark(key, None)
        self.bar.set_postfix_str(f"{study_name(key)} done", refresh=False)
        self.bar.update(1)

    def close(self) -> None:
        self.bar.close()


def run(args: argparse.Namespace) -> int:
    from ..exceptions import InputError
    from ..report import build_report
    from ..studies import STUDIES

    if args.list:
        for key in STUDIES:
            print(study_name(key))
        return 0
    names = [study_name(k) for k in STUDIES]
    keys = ([study_key(known_name(args, "study", k, names)) for k in args.only]
            if args.only else list(STUDIES))
    if args.workers is not None and args.workers < 1:
        raise InputError(f"--workers: expected at least 1, got {args.workers}")
    # Everything the report writes: one folder per study and the page; nothing else in
    # --out is touched.
    out = prepare_out_dir(args.out, [*(f"{k}/" for k in keys), "index.html"], args.overwrite,
                          what="a report")
    shown = (_Bar if sys.stderr.isatty() else _Lines)(keys, sys.stderr)
    try:
        outcome = build_report(out, quick=args.quick, studies=keys, progress=shown.done,
                               on_step=shown.step, workers=args.workers or os.cpu_count() or 1)
    finally:
        shown.close()
    if outcome.replaced:
        print(f"wrote {outcome.index} ({len(outcome.results)} studies, "
              f"{outcome.wall_time_s:.0f} s)")
        if shown.seconds:
            print(f"study times: {shown.summary(keys)}")
    else:
        print(f"every study failed; kept the previous report in {out} as it was")
    if outcome.failures:
        for key, message in outcome.failures.items():
            kept = (f"; kept the previous {key}/" if key in outcome.kept and outcome.replaced
                    else "")
            print(f"auvctl report: study {key} failed: {message}{kept}", file=sys.stderr)
        return 1
    return 0
