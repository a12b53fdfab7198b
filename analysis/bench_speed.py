"""Speed benchmark: the closed loop, the CLI, a campaign and the report, old and new side by side.

Every measurement runs in a fresh Python process with ``PYTHONPATH`` set to the source tree
being measured: this repository and, with ``--baseline DIR``, another checkout of auvctl
(an older commit), so both are measured in the same run on the same machine under the same
load. Only the public API and CLI that every version has are used.

Measured:

- the paper's Case 2 (500 s) with the pseudo-inverse, the closed forms, the fast QP and the
  prioritised QP at 10 Hz and 50 Hz control: best wall time of ``--repeat`` runs after one
  warm-up run;
- ``auvctl simulate paper-case2`` as a process (with and without its figures): the first
  call with an empty compile cache and no kept answers (what a fresh install pays) and the
  next ones;
- the 100-run ``horizontal-faults`` campaign on 2 worker processes (``--campaign``):
  process wall time and peak memory (sum over the process tree, sampled every 0.1 s);
- ``auvctl report --quick`` and the full report of ``make demo`` (``--report``,
  ``--report-full``): wall time and peak memory;
- allocation per call (pinv, fast QP, cvxpy QP) on demands inside the thrust bounds;
- every built-in scenario at its own 10 Hz, best of ``--repeat`` in-process runs, and
  whether its allocation ran inside the compiled loop (``solve_time`` all NaN);
- with ``--pvs DIR`` (a copy of Fossen's PythonVehicleSimulator, its ``src`` folder), its
  ``remus100`` depth-heading autopilot at 50 Hz for its default 10,000 steps (200 s), best
  of ``--repeat``, measured in the same run, beside Case 2 at 50 Hz as steps per second
  (its cost per step grows with the run, as it logs with ``np.vstack``: the comparison is
  at its own default length).

Every measurement records the load average when it started (``uptime``'s 1-minute value):
the machine is shared, and a number taken at load 8 on 2 cores is not one taken idle.

Results are printed and written to ``docs/benchmarks/speed.json`` and ``speed.rst``.

Usage::

    .venv/bin/python analysis/bench_speed.py [--baseline DIR] [--repeat 3] [--campaign]
        [--report] [--report-full] [--pvs DIR] [--no-write]
    .venv/bin/python analysis/bench_speed.py --kernel ROUNDS [--baseline DIR] [--repeat 5]
    .venv/bin/python analysis/bench_speed.py --priority ROUNDS [--baseline DIR] [--repeat 3]

``--kernel`` measures only the closed loop in process (Case 1 and Case 2, pinv, 10 Hz),
the two trees alternating, and prints the times without writing.

``--startup ROUNDS`` measures a fresh process's start-up: ``python -m auvctl simulate
paper-case2 --no-figures`` with a filled compile cache and loop-check answer (what every
run after the first pays), ``auvctl --help`` and ``auvctl scenarios``, this tree and
``--baseline`` alternating, best wall and CPU time of ROUNDS runs each; beside them the
floor every process of the tree pays (Python alone, ``import numpy``, ``import numba``
and Numba's CPU target made ready, which loading any cached function does first), and
the phases of one ``simulate`` process of this tree (timers around its steps). Printed
as JSON, not written.

``--priority ROUNDS`` measures only Case 2 with the prioritised QP on the plain path
(10 Hz), in process: in each tree the allocator as it is (compiled where the tree compiles
it) and with its compiled form taken away (DAQP level by level from Python at each
instant, the path before it was compiled), and the same with a dynamic state-space
controller (``LTIController``, the paper's law plus an integral) and the pseudo-inverse;
the trees alternating, printed without writing.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
OUT = ROOT / "docs" / "benchmarks"

CASE2 = r"""
import json, sys, time
from auvctl.scenario import load_scenario
rows = []
for rate in (10, 50):
    for name in ("pinv", "closed-form", "fast-qp", "prioritized-qp"):
        scen = load_scenario("paper-case2", [f"allocator.name={name}",
                                              f"simulation.control_rate={rate}"])
        alloc = scen.make_allocator()
        scen.run(allocator=alloc)  # warm-up: compile cache, allocator set-up
        times = [_t(scen, alloc) for _ in range(REPEAT)]
        rows.append({"allocator": name, "control_rate_hz": rate,
                     "wall_time_s": min(w for w, _ in times),
                     "cpu_time_s": min(c for _, c in times)})
print(json.dumps(rows))
"""

CASE2_HEAD = r"""
import time
def _t(scen, alloc):
    t0, c0 = time.perf_counter(), time.process_time()
    scen.run(allocator=alloc)
    return time.perf_counter() - t0, time.process_time() - c0
"""

SCENARIOS = r"""
import json, time
import numpy as np
from auvctl.scenario import load_scenario
rows = []
for name in ("paper-case1", "paper-case2", "paper-case2-ftc", "bluerov2-mission"):
    scen = load_scenario(name)
    alloc = scen.make_allocator()
    r = scen.run(allocator=alloc)  # warm-up
    times = []
    for _ in range(REPEAT):
        t0 = time.perf_counter()
        scen.run(allocator=alloc)
        times.append(time.perf_counter() - t0)
    rows.append({"scenario": name, "allocator": scen.allocator,
                 "control_rate_hz": scen.options.control_rate, "wall_time_s": min(times),
                 "compiled_allocation": bool(np.isnan(r.solve_time).all())})
print(json.dumps(rows))
"""

PVS = r"""
import json, time
from python_vehicle_simulator.vehicles import remus100
from python_vehicle_simulator.lib import simulate
best = []
for _ in range(REPEAT):
    v = remus100("depthHeadingAutopilot", 30, 50, 1525, 0.5, 170)
    t0 = time.perf_counter()
    simulate(10000, 0.02, v)
    best.append(time.perf_counter() - t0)
print(json.dumps({"steps": 10000, "sample_time_s": 0.02, "wall_time_s": min(best)}))
"""

ALLOCATION = r"""
import json, time
import numpy as np
from auvctl.allocation import make_allocator
from auvctl.params import load_vehicle
vehicle = load_vehicle("paper-auv")
rng = np.random.default_rng(0)
taus = rng.uniform(-1, 1, (2000, 6)) * [60, 60, 60, 0, 20, 40]   # inside the bounds
out = {}
for name, n in (("pinv", 2000), ("fast-qp", 2000), ("qp", 200)):
    a = make_allocator(name, vehicle)
    a.allocate(taus[0])
    t0 = time.perf_counter()
    for tau in taus[:n]:
        a.allocate(tau)
    out[name] = (time.perf_counter() - t0) / n
print(json.dumps(out))
"""


KERNEL = r"""
import json, time
from auvctl.scenario import load_scenario
rows = {}
for case in ("paper-case1", "paper-case2"):
    scen = load_scenario(case, ["allocator.name=pinv"])
    alloc = scen.make_allocator()
    scen.run(allocator=alloc)  # warm-up: compile cache, allocator set-up
    rows[case] = min(_t(scen, alloc) for _ in range(REPEAT))  # best wall, its CPU
print(json.dumps(rows))
"""

PRIORITY = r"""
import json
import numpy as np
from auvctl.scenario import load_scenario
rows = {}
scen = load_scenario("paper-case2", ["allocator.name=prioritized-qp"])
for label, compiled in (("prioritized-qp", True), ("prioritized-qp, DAQP from Python", False)):
    alloc = scen.make_allocator()
    if not compiled:
        alloc.priority_form = lambda health=None: None
    r = scen.run(allocator=alloc)  # warm-up: compile cache, allocator set-up
    best = min(_t(scen, alloc) for _ in range(REPEAT))
    rows[label] = [*best, bool(np.isnan(r.solve_time).all())]
try:
    import control as ct
    from auvctl.linear.adapters import LTIController
except ImportError:
    LTIController = None
if LTIController is not None:
    pinv = load_scenario("paper-case2", ["allocator.name=pinv"])
    g = pinv.gains
    D = np.zeros((6, 12))
    D[:3, :3] = g.k_v * g.k_rho * np.eye(3)
    D[4, 4] = D[5, 5] = g.k_w * g.k_theta
    D[:, 6:] = -np.diag([g.k_v, g.k_v, g.k_v, 0.0, g.k_w, g.k_w])
    B = np.zeros((4, 12))
    B[0, 0] = B[1, 1] = B[2, 2] = B[3, 5] = 1.0
    C = np.zeros((6, 4))
    C[0, 0] = C[1, 1] = C[2, 2] = C[5, 3] = 5.0
    sys_c = ct.ss(-0.01 * np.eye(4), B, C, D)
    alloc = pinv.make_allocator()
    for label, compiled in (("LTIController + pinv", True),
                            ("LTIController + pinv, force() from Python", False)):
        def run(compiled=compiled):
            c = LTIController(sys_c)
            if not compiled:
                c.compiled_form = lambda periods: None
            t0, c0 = time.perf_counter(), time.process_time()
            r = pinv.run(allocator=alloc, controller=c)
            return time.perf_counter() - t0, time.process_time() - c0, r
        r = run()[2]
        best = min(run()[:2] for _ in range(REPEAT))
        rows[label] = [*best, bool(np.isnan(r.solve_time).all())]
print(json.dumps(rows))
"""


def priority_times(trees: dict[str, Path], rounds: int, repeat: int) -> dict[str, object]:
    """The in-process time of Case 2 with the prioritised QP (compiled and DAQP paths) and
    with a state-space controller (compiled and Python paths) in each tree, alternating the
    trees' order from round to round; each round a fresh process per tree.

    Returns the best wall time, the CPU time of that run and whether the run's allocation
    was compiled, per tree and row over all rounds; every round's values; the 1-minute load
    average before each process and the core count.
    """
    code = CASE2_HEAD + PRIORITY.replace("REPEAT", str(repeat))
    runs: dict[str, list] = {label: [] for label in trees}
    loads = []
    for r in range(rounds):
        order = list(trees.items()) if r % 2 == 0 else list(trees.items())[::-1]
        for label, tree in order:
            loads.append(round(os.getloadavg()[0], 1))
            runs[label].append(_python(tree, code))
    best = {label: {row: min(x[row] for x in rs) for row in rs[0]}
            for label, rs in runs.items()}
    return {"best_wall_cpu_s_compiled": best, "rounds": runs, "load_1min": loads,
            "cores": os.cpu_count()}


#: The floor of a fresh process: what it pays before any auvctl code runs. Numba's
#: ``Cache.load_overload`` refreshes the CPU target (imports and installs every
#: implementation registry, which imports ``scipy.linalg`` for its BLAS check) before it
#: loads a cached function, so the last line is what loading the kernel costs at least.
FLOORS = {
    "python -c pass": "pass",
    "import numpy": "import numpy",
    "import numba": "import numba",
    "import numba; CPU target refreshed": (
        "import numba; from numba.core.registry import cpu_target; "
        "cpu_target.target_context.refresh()"),
    # the same with the garbage collector tuned as the command line tunes it (cli.main)
    "the same, collector as in the CLI": (
        "import gc; gc.set_threshold(10000, *gc.get_threshold()[1:]); import numba; "
        "from numba.core.registry import cpu_target; cpu_target.target_context.refresh(); "
        "gc.freeze()"),
}

#: Timers around the steps of one ``auvctl simulate paper-case2 --no-figures`` process:
#: printed as JSON on standard error, [wall, CPU] per phase [s]. The Numba phases wrap
#: its import, its CPU target's refresh and the cache's load of the kernel.
PHASES = r"""
import contextlib, io, json, sys, time
clock = lambda: (time.perf_counter(), time.process_time())
T0 = clock()
phases = {}
def add(name, t):
    now = clock()
    a = phases.setdefault(name, [0.0, 0.0])
    a[0] += now[0] - t[0]; a[1] += now[1] - t[1]
def timed(name, f):
    def g(*args, **kw):
        t = clock()
        try:
            return f(*args, **kw)
        finally:
            add(name, t)
    return g
t = clock(); import numpy; add("import numpy", t)
t = clock()
import auvctl._jit as J, auvctl.cli as C, auvctl.cli.simulate as S, auvctl.scenario as SC
import auvctl.simulation.result as R
add("import auvctl (the simulate command's modules)", t)
SC.load_scenario = timed("read the scenario", SC.load_scenario)
SC.Scenario.make_allocator = timed("make the allocator", SC.Scenario.make_allocator)
S._loop_warning = timed("loop check (kept answer)", S._loop_warning)
SC.Scenario.run = timed("Scenario.run (all of it)", SC.Scenario.run)
R.SimulationResult.save = timed("write result.npz, result.json", R.SimulationResult.save)
R.SimulationResult.to_csv = timed("write result.csv", R.SimulationResult.to_csv)
first = J.Compiled.dispatcher
def dispatcher(self):
    if "numba" in sys.modules:
        return first(self)
    t = clock(); import numba; add("  Numba: import", t)
    import numba.core.base as B, numba.core.caching as CA
    B.BaseContext.refresh = timed("  Numba: CPU target refresh", B.BaseContext.refresh)
    CA.Cache._load_overload = timed("  Numba: load the kernel from the cache",
                                    CA.Cache._load_overload)
    return first(self)
J.Compiled.dispatcher = dispatcher
sys.argv = ["auvctl", "simulate", "paper-case2", "--no-figures", "--out", OUT, "--overwrite",
            "--no-progress"]
with contextlib.redirect_stdout(io.StringIO()):
    status = C.main()  # as the process itself (what the auvctl script calls)
add("in the process, up to its exit", T0)
print(json.dumps(phases), file=sys.stderr)
sys.exit(status)
"""


def _fresh(tree: Path, argv: list[str], **extra: str) -> dict[str, float]:
    """One fresh process ``python ARGV`` in ``tree``: wall and CPU time [s] from start to
    exit, and the 1-minute load average before it."""
    load = _load()
    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    out = subprocess.run([sys.executable, *argv], env=_env(tree, **extra),
                         stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True,
                         cwd=tempfile.gettempdir())
    wall = time.perf_counter() - t0
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    if out.returncode != 0:
        raise RuntimeError(f"{' '.join(argv)} in {tree} failed: {out.stderr.strip()}")
    return {"wall_time_s": wall,
            "cpu_time_s": (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime),
            "load_average": load, "stderr": out.stderr}


def startup_times(trees: dict[str, Path], rounds: int) -> dict[str, object]:
    """Start-up of fresh processes in each tree, the trees alternating round by round.

    Returns, per tree and command, the best wall time and the best CPU time over the
    rounds (each from its own run), every run's values and the load before it; the floor
    (:data:`FLOORS`, same rounds, interleaved); and the phases of one ``simulate`` process
    of the last tree (:data:`PHASES`).
    """
    with tempfile.TemporaryDirectory() as tmp:
        # Numba's cache where the tree keeps it (next to its modules, or $NUMBA_CACHE_DIR),
        # as a user's runs find it; the loop check's answers in a folder of our own
        caches = {"AUVCTL_CACHE_DIR": f"{tmp}/answers"}
        commands = {
            "simulate paper-case2 --no-figures": lambda label: [
                "-m", "auvctl", "simulate", "paper-case2", "--no-figures", "--out",
                f"{tmp}/{label}/sim", "--overwrite", "--no-progress"],
            "--help": lambda label: ["-m", "auvctl", "--help"],
            "scenarios": lambda label: ["-m", "auvctl", "scenarios"],
        }
        labels = {label: label.split(" ")[0] for label in trees}
        for label, tree in trees.items():  # fill both caches (compiles on a first run)
            _fresh(tree, commands["simulate paper-case2 --no-figures"](labels[label]),
                   **caches)
        runs: dict[str, dict[str, list]] = {lb: {c: [] for c in commands} for lb in trees}
        floor: dict[str, list] = {name: [] for name in FLOORS}
        for r in range(rounds):
            order = list(trees.items()) if r % 2 == 0 else list(trees.items())[::-1]
            for label, tree in order:
                for cmd, argv in commands.items():
                    run = _fresh(tree, argv(labels[label]), **caches)
                    run.pop("stderr")
                    runs[label][cmd].append(run)
            for name, code in FLOORS.items():
                run = _fresh(ROOT, ["-c", code], **caches)
                run.pop("stderr")
                floor[name].append(run)
        last = list(trees)[-1]
        code = PHASES.replace("OUT", repr(f"{tmp}/phases"))
        phases = json.loads(_fresh(trees[last], ["-c", code], **caches)["stderr"]
                            .strip().splitlines()[-1])

    def best(rs: list[dict]) -> dict[str, float]:
        return {"wall_time_s": min(x["wall_time_s"] for x in rs),
                "cpu_time_s": min(x["cpu_time_s"] for x in rs)}

    return {"best": {lb: {c: best(rs) for c, rs in cmds.items()} for lb, cmds in runs.items()},
            "floor_best": {name: best(rs) for name, rs in floor.items()},
            "phases_wall_cpu_s": {"tree": last, **phases},
            "runs": runs, "floor_runs": floor, "cores": os.cpu_count(),
            "python": platform.python_version()}


def kernel_times(trees: dict[str, Path], rounds: int, repeat: int) -> dict[str, object]:
    """The in-process time of Case 1 and Case 2 (pinv, 10 Hz) in each tree, alternating
    the trees' order from round to round; each round a fresh process per tree.

    Returns the best wall time (and the CPU time of that run) per tree and case over all
    rounds, every round's values, and the 1-minute load average before each process.
    """
    code = CASE2_HEAD + KERNEL.replace("REPEAT", str(repeat))
    runs: dict[str, list] = {label: [] for label in trees}
    loads = []
    for r in range(rounds):
        order = list(trees.items()) if r % 2 == 0 else list(trees.items())[::-1]
        for label, tree in order:
            loads.append(round(os.getloadavg()[0], 1))
            runs[label].append(_python(tree, code))
    best = {label: {case: min(x[case] for x in rs) for case in rs[0]}
            for label, rs in runs.items()}
    return {"best_wall_cpu_s": best, "rounds": runs, "load_1min": loads,
            "cores": os.cpu_count()}


#: Where the measured processes keep their bytecode when the environment asks Python not
#: to write any (``PYTHONDONTWRITEBYTECODE``): an install made by pip has its ``.pyc``
#: files, and without them every import compiles its module again (about 1.5 s more for a
#: fresh ``auvctl simulate``), which is not what a user's process pays.
PYCACHE = Path(tempfile.gettempdir()) / "auvctl-bench-pycache"


def _env(tree: Path, **extra: str) -> dict[str, str]:
    env = dict(os.environ, PYTHONPATH=str(tree), MPLBACKEND="Agg")
    if env.pop("PYTHONDONTWRITEBYTECODE", ""):
        env["PYTHONPYCACHEPREFIX"] = str(PYCACHE)
    env.update(extra)
    return env


def _load() -> float:
    """The 1-minute load average now."""
    return round(os.getloadavg()[0], 1)


def _python(tree: Path, code: str, **extra: str) -> object:
    load = _load()
    out = subprocess.run([sys.executable, "-c", code], env=_env(tree, **extra), check=True,
                         capture_output=True, text=True, cwd=tempfile.gettempdir())
    answer = json.loads(out.stdout.strip().splitlines()[-1])
    rows = answer if isinstance(answer, list) else [answer]
    for row in rows:
        if isinstance(row, dict) and "wall_time_s" in row:
            row.setdefault("load_average", load)
    return answer


def _tree_rss(pid: int) -> int:
    """Resident memory of ``pid`` and all its descendants [bytes] (Linux /proc)."""
    children: dict[int, list[int]] = {}
    rss: dict[int, int] = {}
    for entry in os.listdir("/proc"):
        if not entry.isdigit():
            continue
        try:
            with open(f"/proc/{entry}/stat") as fh:
                parts = fh.read().rsplit(")", 1)[1].split()
        except OSError:
            continue
        p = int(entry)
        children.setdefault(int(parts[1]), []).append(p)
        rss[p] = int(parts[21]) * os.sysconf("SC_PAGE_SIZE")
    total, todo = 0, [pid]
    while todo:
        p = todo.pop()
        total += rss.get(p, 0)
        todo += children.get(p, [])
    return total


def _process(tree: Path, argv: list[str], **extra: str) -> dict[str, float]:
    """Run the CLI with ``argv`` in ``tree``: wall time, CPU time and peak tree RSS."""
    code = "import sys; from auvctl.cli import main; sys.argv = ['auvctl'] + sys.argv[1:]; " \
           "sys.exit(main())"
    load = _load()
    t0 = time.perf_counter()
    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    err = tempfile.TemporaryFile()  # a file, not a pipe: a long report cannot block on it
    proc = subprocess.Popen([sys.executable, "-c", code, *argv], env=_env(tree, **extra),
                            stdout=subprocess.DEVNULL, stderr=err, cwd=tempfile.gettempdir())
    peak = 0
    while proc.poll() is None:
        peak = max(peak, _tree_rss(proc.pid))
        time.sleep(0.1)
    wall = time.perf_counter() - t0
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    if proc.returncode != 0:
        err.seek(0)
        raise RuntimeError(f"{' '.join(argv)} in {tree} failed: {err.read().decode()}")
    err.close()
    # CPU time of the process and the descendants it waited for (not forkserver workers).
    cpu = (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)
    return {"wall_time_s": wall, "cpu_time_s": cpu, "peak_rss_MB": peak / 2**20,
            "load_average": load}


def measure(tree: Path, args: argparse.Namespace, baseline: bool = False) -> dict[str, object]:
    print(f"== {tree.name}", flush=True)
    commit = subprocess.run(["git", "-C", str(tree), "rev-parse", "--short", "HEAD"],
                            capture_output=True, text=True).stdout.strip()
    rec: dict[str, object] = {"commit": commit or "unknown"}
    rec["case2"] = _python(tree, CASE2_HEAD + CASE2.replace("REPEAT", str(args.repeat)))
    for r in rec["case2"]:
        print(f"  Case 2, {r['allocator']:11s} {r['control_rate_hz']:2d} Hz: "
              f"{r['wall_time_s']:.3f} s wall, {r.get('cpu_time_s', float('nan')):.3f} s CPU",
              flush=True)
    if not baseline or args.scenarios_baseline:
        rec["scenarios"] = _python(tree, SCENARIOS.replace("REPEAT", str(args.repeat)))
        for r in rec["scenarios"]:
            print(f"  {r['scenario']:17s} ({r['allocator']}, {r['control_rate_hz']:g} Hz): "
                  f"{r['wall_time_s']:.3f} s, compiled allocation "
                  f"{r['compiled_allocation']}", flush=True)
    if args.pvs is not None and not baseline:
        rec["pvs_remus100"] = _python(args.pvs.resolve(),
                                      PVS.replace("REPEAT", str(args.repeat)))
        print(f"  PVS remus100, 10000 steps at 50 Hz: "
              f"{rec['pvs_remus100']['wall_time_s']:.2f} s", flush=True)
    rec["allocation_per_call_s"] = _python(tree, ALLOCATION)
    print("  allocation per call: " + ", ".join(
        f"{k} {1e6 * v:.1f} us" for k, v in rec["allocation_per_call_s"].items()), flush=True)
    with tempfile.TemporaryDirectory() as cache, tempfile.TemporaryDirectory() as tmp:
        cli = {}
        # both caches start empty: Numba's machine code and the CLI's kept answers (the
        # loop check of simulate); an older tree ignores the second
        caches = {"NUMBA_CACHE_DIR": cache, "AUVCTL_CACHE_DIR": f"{cache}/answers"}
        sim = ["simulate", "paper-case2", "--out", f"{tmp}/sim", "--overwrite", "--no-progress"]
        cli["first_no_figures"] = _process(tree, sim + ["--no-figures"], **caches)
        cli["later_no_figures"] = min(
            (_process(tree, sim + ["--no-figures"], **caches) for _ in range(3)),
            key=lambda r: r["wall_time_s"])
        cli["later_with_figures"] = _process(tree, sim, **caches)
        rec["cli_simulate"] = cli
        for k, v in cli.items():
            print(f"  auvctl simulate paper-case2 ({k}): {v['wall_time_s']:.2f} s", flush=True)
        if args.campaign:
            rec["campaign"] = _process(tree, ["campaign", "horizontal-faults", "--workers", "2",
                                              "--out", f"{tmp}/camp", "--overwrite",
                                              "--no-figures", "--no-progress"],
                                       **caches)
            print(f"  campaign horizontal-faults (100 runs, 2 workers): "
                  f"{rec['campaign']['wall_time_s']:.1f} s, "
                  f"{rec['campaign']['peak_rss_MB']:.0f} MB", flush=True)
        if args.report or args.report_full:
            rec["report_quick"] = _process(tree, ["report", "--quick", "--out", f"{tmp}/rq",
                                                  "--overwrite"], **caches)
            print(f"  report --quick: {rec['report_quick']['wall_time_s']:.1f} s, "
                  f"{rec['report_quick']['peak_rss_MB']:.0f} MB", flush=True)
        if args.report_full and (not baseline or args.report_full_baseline):
            rec["report_full"] = _process(tree, ["report", "--out", f"{tmp}/rf", "--overwrite"],
                                          **caches)
            print(f"  report (make demo): {rec['report_full']['wall_time_s']:.1f} s, "
                  f"{rec['report_full']['peak_rss_MB']:.0f} MB", flush=True)
    return rec


def _rst(record: dict) -> list[str]:
    trees = record["trees"]
    names = [f"{t['label']} ({t['commit']})" for t in trees]
    lines = [".. Generated by analysis/bench_speed.py; do not edit.", "",
             f".. list-table:: Measured on {record['machine']['cpu_count']} cores, "
             f"Python {record['machine']['python']} (load average at the start "
             f"{record['machine']['load_average']})",
             "   :header-rows: 1", "", "   * - measurement"]
    lines += [f"     - {n}" for n in names]
    lines_extra: list[str] = []

    def row(label: str, values: list[str]) -> None:
        lines.append(f"   * - {label}")
        lines.extend(f"     - {v}" for v in values)

    def cell(r: dict, digits: int) -> str:
        return f"{r['wall_time_s']:.{digits}f}" + (
            f" ({r['cpu_time_s']:.{digits}f})" if "cpu_time_s" in r else "")

    # Rows by (allocator, rate), in the order of the tree that ran the most: an earlier
    # record (--baseline-record) may lack the allocators added since.
    def key(r: dict) -> tuple[str, int]:
        return r["allocator"], r["control_rate_hz"]

    longest = max((t["case2"] for t in trees), key=len)
    for r in longest:
        row(f"Case 2, ``{r['allocator']}``, {r['control_rate_hz']} Hz, wall (CPU) [s]",
            [next((cell(x, 3) for x in t["case2"] if key(x) == key(r)), "not run")
             for t in trees])
    def ratio(t: dict, a: str, b: str, rate: int) -> str:
        rows = {r["allocator"]: r for r in t["case2"] if r["control_rate_hz"] == rate}
        if a in rows and b in rows:
            return f"{rows[a]['wall_time_s'] / rows[b]['wall_time_s']:.2f}"
        return "not run"

    row("Case 2, ``fast-qp`` / ``pinv`` wall time, 10 Hz [-]",
        [ratio(t, "fast-qp", "pinv", 10) for t in trees])
    row("Case 2, ``fast-qp`` / ``pinv`` wall time, 50 Hz [-]",
        [ratio(t, "fast-qp", "pinv", 50) for t in trees])
    names = [r["scenario"] for r in next((t["scenarios"] for t in trees if "scenarios" in t),
                                         [])]
    for i, name in enumerate(names):
        def scen(t: dict, i: int = i) -> str:
            if "scenarios" not in t:
                return "not run"
            r = t["scenarios"][i]
            where = "compiled" if r["compiled_allocation"] else "Python"
            return f"{r['wall_time_s']:.3f} ({where} allocation; load {r['load_average']:g})"
        row(f"scenario ``{name}``, 10 Hz, best of 3, wall [s]", [scen(t) for t in trees])
    for t in trees:
        if "pvs_remus100" in t:
            pvs = t["pvs_remus100"]
            ours = {(r["allocator"], r["control_rate_hz"]): r for r in t["case2"]}
            mine = ours.get(("pinv", 50))
            if mine is not None:
                steps_ours = 500.0 * 50 / mine["wall_time_s"]
                steps_pvs = pvs["steps"] / pvs["wall_time_s"]
                lines_extra.append(
                    f"Fossen's PythonVehicleSimulator ``remus100`` (depth-heading autopilot, "
                    f"50 Hz, its default {pvs['steps']} steps) took {pvs['wall_time_s']:.2f} s "
                    f"(best of 3, load {pvs['load_average']:g}): {steps_pvs:.0f} steps/s; "
                    f"Case 2 with ``pinv`` at 50 Hz in the same run: {steps_ours:.0f} "
                    f"steps/s, {steps_ours / steps_pvs:.0f} times as many (column "
                    f"\"{t['label']}\").")
    for k in trees[0]["allocation_per_call_s"]:
        row(f"allocation per call, ``{k}`` [us]",
            [f"{1e6 * t['allocation_per_call_s'][k]:.1f}" for t in trees])
    labels = {"first_no_figures": "first after install (compile), no figures",
              "later_no_figures": "later, no figures", "later_with_figures": "later, figures"}
    for k, text in labels.items():
        row(f"``auvctl simulate paper-case2``, {text}, wall (CPU) [s]",
            [cell(t["cli_simulate"][k], 1) for t in trees])
    for key, text in (("campaign", "campaign ``horizontal-faults``, 100 runs, 2 workers"),
                      ("report_quick", "``auvctl report --quick``"),
                      ("report_full", "``make demo`` (full report)")):
        if any(key in t for t in trees):
            # Wall time only: the workers fork from a server process whose CPU time the
            # parent's rusage does not see.
            row(f"{text}, wall [s]", [f"{t[key]['wall_time_s']:.1f}" if key in t
                                      else "not run" for t in trees])
            row(f"{text}, peak memory [MB]", [f"{t[key]['peak_rss_MB']:.0f}" if key in t
                                              else "not run" for t in trees])
    loads = []
    for t in trees:
        found = [r["load_average"] for key in ("case2", "scenarios") for r in t.get(key, [])
                 if "load_average" in r]
        found += [t[k]["load_average"] for k in ("campaign", "report_quick", "report_full")
                  if k in t and "load_average" in t[k]]
        found += [r["load_average"] for r in t.get("cli_simulate", {}).values()
                  if "load_average" in r]
        if found:
            loads.append(f"column \"{t['label']}\": {min(found):g} to {max(found):g}")
    if loads:
        lines += ["", "1-minute load average when each measurement started (2 cores "
                  "shared with other jobs): " + "; ".join(loads) + "."]
    if lines_extra:
        lines += [""] + lines_extra
    earlier = [t for t in trees if "measured" in t]  # records given by --baseline-record
    for t in earlier:
        lines += ["", f"The column \"{t['label']} ({t['commit']})\" was measured earlier, "
                  f"{t['measured']}."]
    if earlier:
        lines += ["", "The last column was measured in this run."]
    return lines


#: Where the hand-kept sections of speed.rst start (measurements of one change, made with
#: their own commands); rewriting the table keeps them.
HAND_MARK = ".. Kept by hand from here on; bench_speed.py keeps it when it rewrites the table."


def _write_rst(record: dict) -> None:
    path = OUT / "speed.rst"
    old = path.read_text() if path.exists() else ""
    kept = old[old.index(HAND_MARK):] if HAND_MARK in old else ""
    path.write_text("\n".join(_rst(record)) + "\n" + ("\n" + kept if kept else ""))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--baseline", type=Path, help="another auvctl checkout to measure beside")
    ap.add_argument("--repeat", type=int, default=3, help="timed Case 2 runs (best is kept)")
    ap.add_argument("--campaign", action="store_true", help="also the 100-run campaign")
    ap.add_argument("--report", action="store_true", help="also report --quick")
    ap.add_argument("--report-full", action="store_true", help="also the full report")
    ap.add_argument("--report-full-baseline", action="store_true",
                    help="the full report of the baseline too (it took about 7 minutes)")
    ap.add_argument("--no-write", action="store_true", help="print only")
    ap.add_argument("--pvs", type=Path, metavar="DIR",
                    help="the src folder of a PythonVehicleSimulator copy, timed beside")
    ap.add_argument("--scenarios-baseline", action="store_true",
                    help="time the built-in scenarios in the baseline checkout too")
    ap.add_argument("--baseline-record", type=Path, action="append", default=[],
                    help="a record measured earlier (one 'trees' entry of a speed.json), "
                         "shown beside; repeatable, instead of --baseline")
    ap.add_argument("--rst-only", action="store_true",
                    help="only rewrite speed.rst from an existing speed.json")
    ap.add_argument("--priority", type=int, metavar="ROUNDS",
                    help="only Case 2 with the prioritised QP (compiled and DAQP paths) and "
                         "with a state-space controller, in process, in this tree and "
                         "--baseline, alternating, ROUNDS rounds; printed as JSON")
    ap.add_argument("--kernel", type=int, metavar="ROUNDS",
                    help="only the in-process Case 1 and Case 2 times (pinv, 10 Hz) of this "
                         "tree and --baseline, alternating, ROUNDS rounds; printed as JSON")
    ap.add_argument("--startup", type=int, metavar="ROUNDS",
                    help="only the start-up of fresh processes (simulate paper-case2 "
                         "--no-figures, --help, scenarios) of this tree and --baseline, "
                         "alternating, ROUNDS rounds, with the floor and the phases of one "
                         "simulate process; printed as JSON")
    args = ap.parse_args()
    if args.startup:
        trees = {"now (this tree)": ROOT}
        if args.baseline is not None:
            trees = {"baseline": args.baseline.resolve(), **trees}
        print(json.dumps(startup_times(trees, args.startup), indent=1))
        return
    if args.priority:
        trees = {"now (this tree)": ROOT}
        if args.baseline is not None:
            trees = {"baseline": args.baseline.resolve(), **trees}
        print(json.dumps(priority_times(trees, args.priority, args.repeat), indent=1))
        return
    if args.kernel:
        trees = {"now (this tree)": ROOT}
        if args.baseline is not None:
            trees = {"baseline": args.baseline.resolve(), **trees}
        print(json.dumps(kernel_times(trees, args.kernel, args.repeat), indent=1))
        return
    if args.rst_only:
        record = json.loads((OUT / "speed.json").read_text())
        _write_rst(record)
        return

    record = {"machine": {"platform": platform.platform(), "cpu_count": os.cpu_count(),
                          "python": platform.python_version(),
                          "load_average": " ".join(f"{x:.1f}" for x in os.getloadavg())},
              "trees": []}
    if args.baseline is not None:
        base = measure(args.baseline.resolve(), args, baseline=True)
        base["label"] = "before (baseline checkout)"
        record["trees"].append(base)
    else:
        record["trees"] += [json.loads(p.read_text()) for p in args.baseline_record]
    new = measure(ROOT, args)
    new["label"] = "now (this tree)"
    record["trees"].append(new)
    if args.no_write:
        return
    OUT.mkdir(parents=True, exist_ok=True)
    (OUT / "speed.json").write_text(json.dumps(record, indent=2) + "\n")
    _write_rst(record)
    print(f"wrote {OUT / 'speed.json'} and {OUT / 'speed.rst'}")


if __name__ == "__main__":
    main()
