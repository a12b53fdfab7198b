"""Profile the report's studies one at a time: where each study's time goes.

Each study runs alone in a fresh Python process under :mod:`cProfile`, through the API
the report uses (``auvctl.studies.load_study(key).run(out, quick=...)``), so its imports
and the first calls of the compiled model functions are counted as a report worker pays
them. The profile's clock is the process's CPU time (on a shared machine wall time
includes the waits for a core). Runs that a study hands to a campaign's worker processes
are not profiled. Printed per study: its wall and CPU time, the load average, the time in
figure saving (``plotting._style.save_figure``, PNG and SVG), in imports, and the auvctl
functions with the largest cumulative time. cProfile slows Python-heavy code
(matplotlib's drawing most) by up to about 2x: the shares are what to read, not the
absolute seconds.

Usage::

    .venv/bin/python analysis/bench_profile_studies.py allocation_methods linear --quick
    .venv/bin/python analysis/bench_profile_studies.py allocation_methods --out DIR --top 30

``--out DIR`` keeps each study's ``KEY_{quick,full}.prof`` there (for ``python -m pstats``)
and its output folder; by default both go to a temporary folder that is removed.
"""

from __future__ import annotations

import argparse
import os
import pstats
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

ONE = r"""
import cProfile, os, sys, time
from pathlib import Path
key, quick, prof, out = sys.argv[1], sys.argv[2] == "quick", sys.argv[3], Path(sys.argv[4])
from auvctl.studies import load_study
out.mkdir(parents=True, exist_ok=True)
load = os.getloadavg()[0]
p = cProfile.Profile(time.process_time)  # CPU time: the machine may be shared
t0, c0 = time.perf_counter(), time.process_time()
p.enable()
load_study(key).run(out, quick=quick)
p.disable()
print(f"{time.perf_counter() - t0:.1f} {time.process_time() - c0:.1f} {load:.1f}")
p.dump_stats(prof)
"""


def summary(prof: Path, top: int) -> list[tuple[str, float]]:
    """``(label, cumulative seconds)``: figures, imports, then the top auvctl functions."""
    stats = pstats.Stats(str(prof)).stats  # type: ignore[attr-defined]

    def largest(match) -> float:
        return max((v[3] for k, v in stats.items() if match(k)), default=0.0)

    rows = [("save_figure (PNG + SVG)",
             largest(lambda k: k[0].endswith("_style.py") and k[2] == "save_figure")),
            ("imports", largest(lambda k: k[2] == "_find_and_load"))]
    own = sorted(((v[3], k) for k, v in stats.items()
                  if "auvctl" in k[0] and "/studies/" not in k[0] and "_style.py" not in k[0]
                  and "_jit.py" not in k[0]), reverse=True)
    for seconds, (path, _, name) in own[:top]:
        rows.append((f"{path.split('auvctl/')[-1]}:{name}", seconds))
    return rows


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("studies", nargs="+", metavar="KEY", help="study keys (as in STUDIES)")
    ap.add_argument("--quick", action="store_true", help="the studies' quick versions")
    ap.add_argument("--out", type=Path, help="keep profiles and outputs here")
    ap.add_argument("--top", type=int, default=12, help="auvctl functions listed per study")
    args = ap.parse_args()
    mode = "quick" if args.quick else "full"
    with tempfile.TemporaryDirectory(prefix="auvctl-profile-") as tmp:
        base = args.out or Path(tmp)
        base.mkdir(parents=True, exist_ok=True)
        env = dict(os.environ, MPLBACKEND="Agg",
                   PYTHONPATH=os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]))
        for key in args.studies:
            prof = base / f"{key}_{mode}.prof"
            res = subprocess.run([sys.executable, "-c", ONE, key, mode, str(prof),
                                  str(base / f"{key}_{mode}")], env=env, capture_output=True,
                                 text=True, check=False)
            if res.returncode != 0:
                sys.exit(f"{key}: the study failed:\n{res.stderr[-2000:]}")
            wall, cpu, load = res.stdout.split()[-3:]
            print(f"{key} ({mode}): {wall} s wall, {cpu} s CPU in this process, load {load} "
                  f"on {os.cpu_count()} CPUs")
            for label, seconds in summary(prof, args.top):
                print(f"  {seconds:8.1f} s  {label}")


if __name__ == "__main__":
    main()
