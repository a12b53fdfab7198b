"""Benchmark of a fault campaign: the 100-run horizontal-fault campaign.

Runs the built-in campaign ``horizontal-faults`` -- all 10 single and double faults of the
horizontal thrusters T1-T4 x 5 fault times x 2 allocators (pseudo-inverse and the bounded
least-squares QP, solved by DAQP; ``--allocators pinv,qp`` swaps in the cvxpy/Clarabel
formulation of the same QP), 100 closed-loop runs of the paper's 500 s mission -- over local
worker processes and
reports the wall time (the issue asks for under 5 minutes on a 2-core machine), the summed
per-run time and the load average of the machine while it ran (other work on the machine
slows it down). The campaign's table, summary and figures go to ``--out``.

Written (unless ``--no-write``): ``docs/benchmarks/campaign.json``, ``campaign.rst`` (the
timing table that ``docs/faults.rst`` includes) and ``campaign_runs.csv`` (the campaign's
table, which the docs' gallery example plots).

Usage::

    .venv/bin/python analysis/bench_campaign.py [--workers 2] [--out out/bench/campaign]
        [--campaign horizontal-faults] [--allocators pinv,qp] [--no-write]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import shutil
import time
from pathlib import Path

from auvctl.campaign import load_campaign, parse_campaign, run_campaign, summarize
from auvctl.config import read_toml, resolve_file
from auvctl.plotting.campaign import save_campaign_figures

ROOT = Path(__file__).resolve().parent.parent
DOCS = ROOT / "docs" / "benchmarks"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--campaign", default="horizontal-faults")
    ap.add_argument("--workers", type=int, default=os.cpu_count() or 1)
    ap.add_argument("--out", default=str(ROOT / "out" / "bench" / "campaign"))
    ap.add_argument("--allocators", default=None,
                    help="comma-separated allocators instead of the campaign's")
    ap.add_argument("--no-write", action="store_true", help="print only")
    args = ap.parse_args()

    campaign = load_campaign(args.campaign)
    suffix = ""
    if args.allocators:
        path = resolve_file("campaigns", args.campaign)
        doc = read_toml(path)
        doc.setdefault("axes", {})["allocators"] = args.allocators.split(",")
        campaign = parse_campaign(doc, path.name, path.parent, str(path))
        suffix = "_" + args.allocators.replace(",", "_")
    load_before = os.getloadavg()
    t0 = time.perf_counter()
    res = run_campaign(campaign, args.out, workers=args.workers, overwrite=True,
                       progress=True)
    wall = time.perf_counter() - t0
    load_after = os.getloadavg()
    figures = save_campaign_figures(res.rows, args.out,
                                    limit=campaign.runs[0].success["max_error"])
    per_run = [r["wall_time_s"] for r in res.rows]
    by_alloc: dict[str, list[float]] = {}
    for r in res.rows:
        by_alloc.setdefault(r["allocator"], []).append(r["wall_time_s"])
    record = {
        "campaign": campaign.name, "runs": len(campaign), "failed": res.failed,
        "successful": sum(bool(r["success"]) for r in res.rows),
        "workers": args.workers, "cpus": os.cpu_count(), "wall_time_s": round(wall, 1),
        "sum_of_run_times_s": round(sum(per_run), 1),
        "mean_run_time_s": {k: round(sum(v) / len(v), 2) for k, v in by_alloc.items()},
        "load_average_1min_before": round(load_before[0], 2),
        "load_average_1min_after": round(load_after[0], 2),
        "python": platform.python_version(), "machine": platform.machine(),
        "date": time.strftime("%Y-%m-%d"),
    }
    print(json.dumps(record, indent=2))
    print(summarize(res.rows).to_markdown(3))
    print("figures:", ", ".join(f"{args.out}/{s}.png" for s, _ in figures))
    if args.no_write:
        return
    DOCS.mkdir(parents=True, exist_ok=True)
    record["allocators"] = sorted(by_alloc)
    (DOCS / f"campaign{suffix}.json").write_text(json.dumps(record, indent=2) + "\n")
    rows = [
        ("campaign", f"``{campaign.name}`` ({len(campaign)} runs of "
                     f"{campaign.runs[0].scenario.duration} s)"),
        ("worker processes / CPUs", f"{args.workers} / {os.cpu_count()}"),
        ("wall time", f"{wall:.0f} s ({wall / 60:.1f} min; limit 5 min)"),
        ("sum of the runs' own times", f"{sum(per_run):.0f} s"),
        ("mean time per run", ", ".join(f"{k} {v:.2f} s" for k, v in
                                        record["mean_run_time_s"].items())),
        ("load average (1 min) before / after",
         f"{load_before[0]:.2f} / {load_after[0]:.2f}"),
        ("allocators", ", ".join(sorted(by_alloc))),
        ("failed runs", str(res.failed)),
        ("measured", f"{record['date']}, Python {record['python']}, {record['machine']}"),
    ]
    w0 = max(len(a) for a, _ in rows)
    w1 = max(len(b) for _, b in rows)
    line = "=" * w0 + "  " + "=" * w1
    text = "\n".join([line, f"{'quantity':<{w0}}  value", line]
                     + [f"{a:<{w0}}  {b}" for a, b in rows] + [line]) + "\n"
    (DOCS / f"campaign{suffix}.rst").write_text(text)
    shutil.copyfile(Path(args.out) / "campaign.csv", DOCS / f"campaign_runs{suffix}.csv")
    print(f"wrote {DOCS}/campaign{suffix}.json, .rst and campaign_runs{suffix}.csv")


if __name__ == "__main__":
    main()
