"""``auvctl campaign``: run a fault campaign (a grid or random sample of closed-loop runs)."""

from __future__ import annotations

import argparse
import sys

from ._common import (
    Progress,
    add_format_arguments,
    exit_status,
    interrupt_name,
    output_format,
    print_output,
    print_written,
    terminal_width,
)

_OUT_DEFAULT = "out/campaign/<campaign name>"

#: The library says what to pass in Python; the command line says which flag.
_FLAG_WORDING = (("resume=True", "--resume"), ("overwrite=True", "--overwrite"),
                 ("another output folder", "another --out"), ("workers=1", "--workers 1"))


def _in_flags(exc: Exception) -> Exception:
    """The same error, its message worded with this command's flags."""
    text = str(exc)
    for python, flag in _FLAG_WORDING:
        text = text.replace(python, flag)
    return type(exc)(text)


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "campaign",
        help="run a fault campaign over fault sets, times, kinds, currents and allocators",
        description="Run every run of a campaign file (a built-in name such as "
        "horizontal-faults, or a TOML file; see auvctl.campaign.spec for its keys) in parallel "
        "over local processes, or on a Dask cluster with --scheduler. Each finished run is "
        "appended to runs.jsonl in --out at once; an interrupted campaign continues with "
        "--resume. Writes the table (campaign.csv, and campaign.parquet if pyarrow is "
        "installed), a summary per fault set and allocator (summary.csv/.md) and figures.",
    )
    p.add_argument("campaign", nargs="?", help="built-in campaign name or path of a TOML file")
    p.add_argument("--list", action="store_true",
                   help="list the built-in campaigns and exit (as 'auvctl list campaigns')")
    p.add_argument("--workers", type=int, default=None, metavar="N",
                   help="local worker processes (default: one per CPU; 1 runs in this "
                        "process)")
    p.add_argument("--scheduler", metavar="ADDRESS", default=None,
                   help="run on the Dask cluster of this scheduler (e.g. tcp://host:8786) "
                        "instead of local processes")
    p.add_argument("--out", metavar="DIR", default=_OUT_DEFAULT,
                   help=f"output folder (default: {_OUT_DEFAULT})")
    p.add_argument("--resume", action="store_true",
                   help="continue the campaign whose results are in --out, without redoing "
                        "finished runs")
    p.add_argument("--overwrite", action="store_true",
                   help="discard the results in --out and start over")
    p.add_argument("--retry-failed", action="store_true",
                   help="with --resume, also redo the runs recorded as failed")
    p.add_argument("--timeout", type=float, default=10.0, metavar="S",
                   help="how long to wait for the scheduler [s] (default 10)")
    p.add_argument("--no-figures", action="store_true", help="skip the summary figures")
    p.add_argument("--no-progress", action="store_true",
                   help="no progress on stderr (a bar on a terminal, a line every few "
                        "seconds otherwise)")
    add_format_arguments(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from ..campaign import builtin_campaigns, load_campaign, run_campaign
    from ..exceptions import AuvctlError, InputError

    if args.list:
        import textwrap

        for name in builtin_campaigns():
            c = load_campaign(name)
            print(textwrap.fill(f"{name:24s} {len(c):4d} runs  {c.description}",
                                terminal_width(args), subsequent_indent=" " * 36))
        return 0
    if not args.campaign:
        raise InputError("expected a campaign (a built-in name or a TOML file); "
                         "'auvctl campaign --list' shows the built-in ones")
    if args.workers is not None and args.workers < 1:
        raise InputError(f"--workers: expected a positive number, got {args.workers}")
    from .._files import check_name

    fmt = output_format(args)
    campaign = load_campaign(args.campaign)
    out = (args.out if args.out != _OUT_DEFAULT
           else f"out/campaign/{check_name(campaign.name, 'campaign name')}")
    figures_written: tuple[str, ...] = ()
    if not args.no_figures:
        from ..plotting.campaign import FIGURE_STEMS

        figures_written = tuple(f"{stem}.{ext}" for stem in FIGURE_STEMS
                                for ext in ("png", "svg"))
    shown = not (fmt == "json" or args.no_progress)
    show_bar = shown and sys.stderr.isatty()
    # Not a terminal: a plain line every few seconds instead of the bar.
    lines = Progress(campaign.name, len(campaign), "runs", enabled=shown and not show_bar)
    try:
        result = run_campaign(campaign, out, workers=args.workers, scheduler=args.scheduler,
                              resume=args.resume, overwrite=args.overwrite,
                              retry_failed=args.retry_failed, progress=show_bar,
                              connect_timeout=args.timeout, also_writes=figures_written,
                              on_row=(lambda row: lines.update(1, row.get("run_id", "")))
                              if lines.enabled else None)
        lines.close()
    except AuvctlError as exc:
        raise _in_flags(exc) from exc
    except KeyboardInterrupt as exc:
        from pathlib import Path

        from ..campaign import JSONL, read_rows

        done = len(read_rows(Path(out) / JSONL))
        print(f"auvctl campaign: {interrupt_name(exc)}; {done} of {len(campaign)} runs are "
              f"saved in {out}; continue with --resume", file=sys.stderr)
        return exit_status(exc)
    files = [str(f) for f in result.files]
    figures = []
    if not args.no_figures and result.rows:
        from ..plotting.campaign import save_campaign_figures
        from ._common import lock_out_dir

        lock_out_dir(out, "a campaign")  # the figures are part of the campaign's output

        limit = campaign.runs[0].success["max_error"]
        figures = save_campaign_figures(result.rows, out, limit=limit)
        files += [f"{out}/{stem}.{ext}" for stem, _ in figures for ext in ("png", "svg")]
    ok = sum(r["status"] == "ok" for r in result.rows)
    success = sum(bool(r["success"]) for r in result.rows)
    summary = {"campaign": campaign.name, "runs": len(campaign), "ran": result.ran,
               "resumed": result.resumed, "failed": result.failed, "ok": ok,
               "successful": success, "complete": result.complete,
               "wall_time_s": result.wall_time_s, "files": files}
    from ..campaign import summarize

    table = summarize(result.rows)
    before = [f"{campaign.name}: {len(campaign)} runs ({result.ran} run now, {result.resumed} "
              f"resumed) in {result.wall_time_s:.1f} s; {result.failed} failed, "
              f"{sum(r['status'] == 'not applicable' for r in result.rows)} not applicable "
              f"(the strategy cannot act for that vehicle and fault set), {success} "
              "reached the end of the path", ""]
    print_output(args, [table], summary, before=before)
    if fmt == "text":
        for r in result.rows:
            if r["status"] == "error":
                print(f"  failed: {r['run_id']} ({r['fault_set']} at {r['fault_time_s']} s, "
                      f"{r['allocator']}): {r['error']}")
        print()
        print_written(files, terminal_width(args))
    return 0
