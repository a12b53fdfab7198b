"""Fault campaigns: many closed-loop runs over fault sets, times, kinds, currents, allocators.

A campaign file (TOML, read through the strict :class:`~auvctl.config.TableReader`) names a
base scenario and the values to vary. Each run is the base scenario with its faults,
allocator, ocean current, plant-parameter error and health estimate replaced; the runs are
every combination of the values (``mode = "grid"``) or ``samples`` random draws from them
(``mode = "random"``). Each run is a simulation (:meth:`auvctl.scenario.Scenario.run`); the
results form one table, a row per run holding its inputs and its metrics.

Layout (units in brackets; every key but ``name`` and ``scenario`` is optional)::

    name = "horizontal-faults"
    description = "free text"
    scenario = "paper-case1"      # base scenario: built-in name, or a path relative to this file
    set = ["duration=300"]        # overrides of the base scenario, as `auvctl simulate --set`
    mode = "grid"                 # "grid" (every combination) or "random"
    samples = 50                  # number of random draws (mode = "random" only)
    seed = 0                      # master seed; run k's seed is derived from (seed, k)

    [faults]
    thrusters = ["T1", "T2", "T3", "T4"]   # fault sets: every combination of these ...
    sizes = [1, 2]                         # ... with these numbers of thrusters (10 sets)
    sets = [["T4", "T1"]]                  # and/or sets listed one by one
    times = [50.0, 125.0, 200.0]           # fault times [s]; random mode: {min = .., max = ..}
    kinds = ["total"]                      # kinds of auvctl.faults.FAULT_KINDS, or inline
                                           # tables {kind = "partial", effectiveness = 0.3}
    stagger = 0.0                          # [s] between successive faults of one set

    [axes]
    allocators = ["pinv", "qp"]            # auvctl.allocation.ALLOCATOR_NAMES
    ocean_currents = [[0.0, 0.0, 0.0]]     # NED [m/s]
    parameter_uncertainty = [0.0]          # relative sd of the plant's hydrodynamic and
                                           # thruster coefficients about the model [-]
    detection_delays = [0.0]               # oracle: fault to allocator reconfiguration [s]
    health = ["oracle"]                    # "oracle" (the paper's) or "detector"
    strategies = ["paper-pinv", "fault-aware"]   # instead of allocators: allocator and
                                           # guidance together (auvctl.strategy.STRATEGIES)
    settings = [{label = "v_max 0.1", set = ["controller.v_max=0.1"]}]
                                           # swept settings: each a label and overrides of
                                           # the base scenario (as `set`), one run each

    [detector]                             # health = "detector": auvctl.detection settings
    sensors = "current+speed"              # and any other DetectorSettings field
    noise_current = 0.1                    # current-sensor noise sd [A]
    noise_speed = 0.02                     # speed-sensor noise sd [rps]

    [success]
    final_error = 0.5                      # reached the end: final position error <= [m]
    max_error = 2.0                        # and max position error after the fault <= [m]
    max_cross_track = 0.5                  # optional: and max distance to the path <= [m]
    max_heading_deviation = 0.5            # optional: and max |heading - its command| after
                                           # the fault <= [rad]

Running (:func:`run_campaign`): in parallel over local processes
(:class:`concurrent.futures.ProcessPoolExecutor`) by default, or on a Dask distributed
cluster given its scheduler address. Each run's randomness (plant-parameter draws, sensor
noise) comes from its own seed, derived from the master seed and the run's index, so the
table does not depend on where or in which order the runs execute. Each finished row is
appended at once to ``runs.jsonl`` in the output folder (keyed by the run id); a run that
raises is recorded with its error and the campaign goes on; an interrupted campaign resumes
(``resume=True``) without redoing the runs already in ``runs.jsonl``. At the end the table
is written as ``campaign.csv`` (and ``campaign.parquet`` when pyarrow is installed; it is
not a dependency) with a summary per fault set and allocator (``summary.csv``/``.md``).
"""

from __future__ import annotations

import copy
import hashlib
import itertools
import json
import math
import os
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from typing import Any

import numpy as np

from .allocation import ALLOCATOR_NAMES
from .config import TableReader, builtin_names, read_toml, resolve_file
from .exceptions import OutputExistsError, ParameterError, SimulationError
from .faults import FAULT_KINDS
from .params import Vehicle
from .tables import Table
from .thruster import ThrusterParams

__all__ = [
    "COLUMNS",
    "HEALTH_MODES",
    "RunSpec",
    "Campaign",
    "CampaignResult",
    "builtin_campaigns",
    "load_campaign",
    "parse_campaign",
    "execute_run",
    "perturb_vehicle",
    "run_campaign",
    "read_rows",
    "read_table",
    "summarize",
    "write_table",
]

#: Health-estimate modes of a run.
HEALTH_MODES = ("oracle", "detector")

#: Columns of the result table, in order: the run's inputs, then its outcome and metrics.
COLUMNS: tuple[str, ...] = (
    "run_id", "index", "seed", "fault_set", "n_faults", "fault_time_s", "fault_kind",
    "allocator", "health", "detection_delay_s", "current_north_m_s", "current_east_m_s",
    "current_down_m_s", "parameter_uncertainty", "strategy", "setting",
    "status", "error", "success", "final_position_error_m", "max_position_error_m",
    "max_position_error_after_fault_m", "rms_position_error_m", "max_abs_heading_error_rad",
    "max_cross_track_m", "max_heading_deviation_after_fault_rad", "max_abs_error_x_m",
    "max_abs_error_y_m", "max_abs_error_z_m",
    "saturated_time_s", "energy_J", "detections", "first_detection_delay_s",
    "missed_detections", "false_alarms", "wall_time_s",
)

#: Columns that depend on the machine, not on the inputs (left out when comparing tables).
NONDETERMINISTIC = ("wall_time_s",)

JSONL = "runs.jsonl"
MANIFEST = "campaign.json"
TABLE = "campaign"


# ---------------------------------------------------------------------------------------
# The campaign file
# ---------------------------------------------------------------------------------------
@dataclass(frozen=True)
class RunSpec:
    """Everything one run needs, as plain data (picklable, JSON-able).

    Attributes
    ----------
    index : int
        Position in the campaign (0-based).
    run_id : str
        ``"<index>-<hash of the inputs>"``; the key of the row in ``runs.jsonl``.
    seed : int
        The run's seed (parameter draws, sensor noise).
    inputs : dict
        The varied values: ``fault_set`` (thruster names), ``fault_time_s``, ``kind``,
        ``kind_options``, ``fault_kind`` (label), ``allocator``, ``health``,
        ``detection_delay_s``, ``ocean_current`` [m/s], ``parameter_uncertainty``.
    scenario : dict
        The base scenario document with the campaign's ``set`` overrides applied.
    base_dir : str
        Folder against which the scenario's relative paths resolve.
    detector : dict
        Detector settings (``DetectorSettings`` fields) and ``noise_current``,
        ``noise_speed``.
    success : dict
        ``final_error`` and ``max_error`` [m].
    stagger : float
        Time between successive faults of the set [s].
    source : str
        Campaign file name, for error messages.
    """

    index: int
    run_id: str
    seed: int
    inputs: dict
    scenario: dict
    base_dir: str
    detector: dict
    success: dict
    stagger: float = 0.0
    source: str = "<campaign>"


@dataclass(frozen=True)
class Campaign:
    """A validated campaign.

    Attributes
    ----------
    name, description : str
        Identification.
    file : str
        Where it was read from.
    mode : {"grid", "random"}
        How the runs were generated.
    seed : int
        Master seed.
    runs : tuple of RunSpec
        The runs, in index order.
    """

    name: str
    description: str
    file: str
    mode: str
    seed: int
    runs: tuple[RunSpec, ...]

    def __len__(self) -> int:
        return len(self.runs)

    def fingerprint(self) -> str:
        """Hash of every run id: two campaigns with the same fingerprint have the same runs."""
        return hashlib.sha1("\n".join(r.run_id for r in self.runs).encode()).hexdigest()[:16]


def builtin_campaigns() -> list[str]:
    """Names of the campaign files shipped with auvctl (``auvctl/data/campaigns``)."""
    return builtin_names("campaigns")


def load_campaign(name_or_path: str | Path) -> Campaign:
    """Read and validate a campaign file (or a built-in campaign by name).

    Parameters
    ----------
    name_or_path : str or pathlib.Path
        A name of :func:`builtin_campaigns` or a path to a ``.toml`` file.

    Returns
    -------
    Campaign

    Raises
    ------
    ParameterError
        For a missing file, invalid TOML, an unknown key, a wrong type, an empty list of
        values, an unknown thruster, kind or allocator, or a run whose scenario is invalid;
        the message names the file and the key. Nothing runs before the whole file is valid.
    """
    path = resolve_file("campaigns", name_or_path)
    return parse_campaign(read_toml(path), source_name=path.name, base_dir=path.parent,
                          file=str(path))


def _nonempty_list(reader: TableReader, key: str, default: Any) -> list:
    value = reader.raw(key, default)
    if not isinstance(value, list):
        raise reader.error(key, "a list of values", value)
    if not value:
        raise ParameterError(f"{reader.where(key)}: the list is empty, so the campaign would "
                             "have no runs; give at least one value")
    return value


def _kind_entries(reader: TableReader) -> list[tuple[str, dict, str]]:
    raw = _nonempty_list(reader, "kinds", ["total"])
    out = []
    for i, item in enumerate(raw):
        where = f"kinds[{i}]"
        if isinstance(item, str):
            kind, opts = item, {}
        elif isinstance(item, dict):
            t = TableReader(item, reader.source, f"{reader.prefix}.{where}")
            kind = t.string("kind", choices=tuple(FAULT_KINDS))
            known = FAULT_KINDS[kind].options
            opts = {k: t.number(k) for k in list(t.keys()) if k != "kind" and k in known}
            t.finish()
        else:
            raise reader.error(where, "a kind name or an inline table {kind = ...}", item)
        if kind not in FAULT_KINDS:
            raise reader.error(where, "one of " + ", ".join(repr(k) for k in FAULT_KINDS),
                               kind)
        label = kind + ("(" + ",".join(f"{k}={v:g}" for k, v in sorted(opts.items())) + ")"
                        if opts else "")
        out.append((kind, opts, label))
    return out


def _seed_for(master: int, index: int) -> int:
    return int(np.random.SeedSequence([master, index]).generate_state(1)[0])


def _run_id(index: int, inputs: dict) -> str:
    text = json.dumps(inputs, sort_keys=True, default=float)
    return f"{index:04d}-{hashlib.sha1(text.encode()).hexdigest()[:8]}"


def parse_campaign(data: dict[str, Any], source_name: str = "<campaign>",
                   base_dir: Path | None = None, file: str = "") -> Campaign:
    """Build a :class:`Campaign` from a parsed TOML document (see the module docstring).

    Parameters
    ----------
    data : dict
        The document.
    source_name : str
        Name used in error messages.
    base_dir : pathlib.Path, optional
        Folder against which the base scenario path resolves.
    file : str
        Recorded in the campaign.

    Returns
    -------
    Campaign
    """
    from .scenario import apply_overrides, builtin_scenarios, parse_scenario

    top = TableReader(data, source_name)
    name = top.string("name")
    description = top.string("description", "")
    top.string("source", "")
    scenario_ref = top.string("scenario")
    overrides = top.raw("set", [])
    if not isinstance(overrides, list) or not all(isinstance(o, str) for o in overrides):
        raise top.error("set", "a list of 'key=value' strings", overrides)
    mode = top.string("mode", "grid", choices=("grid", "random"))
    seed = top.integer("seed", 0, minimum=0)
    samples = top.integer("samples", 0, minimum=1) if mode == "random" else 0
    if mode == "random" and not top.has("samples"):
        raise ParameterError(f"{top.where('samples')}: mode = 'random' needs the number of "
                             "draws, e.g. samples = 50")
    if mode == "grid" and top.has("samples"):
        raise ParameterError(f"{top.where('samples')}: only used with mode = 'random'; "
                             "remove it or set mode = 'random'")

    # Base scenario: resolved like `auvctl simulate` resolves it, relative to this file.
    if scenario_ref in builtin_scenarios() or base_dir is None:
        scen_path = resolve_file("scenarios", scenario_ref)
    else:
        p = Path(scenario_ref)
        scen_path = p if p.is_absolute() else base_dir / p
        if not scen_path.exists():
            raise ParameterError(f"{top.where('scenario')}: {scenario_ref!r} is neither a "
                                 f"built-in scenario ({', '.join(builtin_scenarios())}) nor "
                                 f"a file ({scen_path} does not exist)")
    try:
        base_doc = apply_overrides(read_toml(scen_path), overrides)
        base = parse_scenario(base_doc, source_name=scen_path.name, base_dir=scen_path.parent)
    except ParameterError as exc:
        raise ParameterError(f"{top.where('scenario')}: {exc}") from exc
    vehicle = base.vehicle

    ft = top.table("faults", {})
    sets: list[tuple[str, ...]] = []
    if ft.has("thrusters") or ft.has("sizes"):
        names = _nonempty_list(ft, "thrusters", list(vehicle.thruster_names))
        sizes = _nonempty_list(ft, "sizes", [1])
        idx = []
        for i, nm in enumerate(names):
            try:
                idx.append(vehicle.thruster_index(nm))
            except ParameterError as exc:
                raise ParameterError(f"{ft.where(f'thrusters[{i}]')}: {exc}") from exc
        for i, size in enumerate(sizes):
            if isinstance(size, bool) or not isinstance(size, int) or not 0 <= size <= len(idx):
                raise ft.error(f"sizes[{i}]", f"an integer in 0..{len(idx)}", size)
            for combo in itertools.combinations(sorted(set(idx)), size):
                sets.append(tuple(vehicle.thruster_names[j] for j in combo))
    for i, entry in enumerate(ft.raw("sets", [])) if ft.has("sets") else []:
        if not isinstance(entry, list):
            raise ft.error(f"sets[{i}]", "a list of thruster names, e.g. ['T4', 'T1']", entry)
        names = []
        for nm in entry:
            try:
                names.append(vehicle.thruster_names[vehicle.thruster_index(nm)])
            except ParameterError as exc:
                raise ParameterError(f"{ft.where(f'sets[{i}]')}: {exc}") from exc
        if len(set(names)) != len(names):
            raise ft.error(f"sets[{i}]", "distinct thrusters", entry)
        sets.append(tuple(names))
    if ft.has("sets") and not ft.raw("sets"):
        raise ParameterError(f"{ft.where('sets')}: the list is empty, so the campaign would "
                             "have no runs; give at least one set")
    if not sets:
        sets = [()]  # no fault table: fault-free runs
    time_range = None
    times: list[float] = []
    kinds: list[tuple[str, dict, str]] = [("total", {}, "total")]
    if sets == [()]:
        for key in ("times", "kinds"):
            if ft.has(key):
                raise ParameterError(f"{ft.where(key)}: given, but no fault sets are "
                                     "(faults.thrusters and faults.sizes, or faults.sets)")
    else:
        times_raw = ft.raw("times")
        if isinstance(times_raw, dict):
            if mode != "random":
                raise ft.error("times", "a list of times [s] (a {min, max} range needs "
                                        "mode = 'random')", times_raw)
            rt = TableReader(times_raw, source_name, "faults.times")
            time_range = (rt.number("min", nonnegative=True),
                          rt.number("max", nonnegative=True))
            rt.finish()
            if time_range[1] < time_range[0]:
                raise ft.error("times", "a range with min <= max [s]", times_raw)
        else:
            times_list = _nonempty_list(ft, "times", None)
            if not all(_is_number(v) and math.isfinite(v) for v in times_list):
                raise ft.error("times", "a list of numbers [s]", times_list)
            times = [float(v) for v in times_list]
        for tm in times + (list(time_range) if time_range else []):
            if not 0 <= tm <= base.duration:
                raise ParameterError(f"{ft.where('times')}: {tm:g} s is outside the base "
                                     f"scenario's run [0, {base.duration:g}] s")
        kinds = _kind_entries(ft)
    stagger = ft.number("stagger", 0.0, nonnegative=True)
    ft.finish()

    ax = top.table("axes", {})
    from .strategy import STRATEGIES

    strategies = _nonempty_list(ax, "strategies", [None])
    if ax.has("strategies") and ax.has("allocators"):
        raise ParameterError(f"{ax.where('strategies')}: give allocators or strategies, not "
                             "both (a strategy names its allocator)")
    for i, sname in enumerate(strategies):
        if sname is not None and sname not in STRATEGIES:
            raise ax.error(f"strategies[{i}]", "one of " + ", ".join(map(repr, STRATEGIES)),
                           sname)
    if ax.has("strategies") and sets == [()]:
        raise ParameterError(f"{ax.where('strategies')}: a fault-tolerance map needs fault "
                             "sets to fly each strategy through; give [faults] sets, or "
                             "thrusters and sizes")
    settings: list[dict[str, Any]] = [{"label": "", "set": []}]
    if ax.has("settings"):
        settings = []
        for i, entry in enumerate(_nonempty_list(ax, "settings", None)):
            if not isinstance(entry, dict):
                raise ax.error(f"settings[{i}]", "a table {label = '...', set = [...]}", entry)
            sr = TableReader(entry, source_name, f"axes.settings[{i}]")
            label = sr.string("label")
            sets_ = sr.raw("set")
            if not isinstance(sets_, list) or not all(isinstance(o, str) for o in sets_):
                raise sr.error("set", "a list of 'key=value' strings", sets_)
            sr.finish()
            settings.append({"label": label, "set": list(sets_)})
    allocators = _nonempty_list(ax, "allocators", [base.allocator])
    for i, a in enumerate(allocators):
        if a not in ALLOCATOR_NAMES:
            raise ax.error(f"allocators[{i}]", "one of " + ", ".join(map(repr,
                                                                         ALLOCATOR_NAMES)), a)
    currents = _nonempty_list(ax, "ocean_currents", [base.ocean_current.tolist()])
    for i, c in enumerate(currents):
        if (not isinstance(c, list) or len(c) != 3
                or not all(_is_number(x) and math.isfinite(x) for x in c)):
            raise ax.error(f"ocean_currents[{i}]", "[north, east, down] in m/s", c)
    uncert = _nonempty_list(ax, "parameter_uncertainty", [0.0])
    delays = _nonempty_list(ax, "detection_delays", [0.0])
    for key, values in (("parameter_uncertainty", uncert), ("detection_delays", delays)):
        for i, v in enumerate(values):
            if not _is_number(v) or not math.isfinite(v) or v < 0:
                raise ax.error(f"{key}[{i}]", "a non-negative number", v)
    for i, u in enumerate(uncert):
        if u > 0.3:
            raise ax.error(f"parameter_uncertainty[{i}]", "a relative sd <= 0.3 (draws are "
                                                          "clipped at +-2 sd)", u)
    health = _nonempty_list(ax, "health", ["oracle"])
    for i, h in enumerate(health):
        if h not in HEALTH_MODES:
            raise ax.error(f"health[{i}]", "'oracle' or 'detector'", h)
    ax.finish()

    dt_ = top.table("detector", {})
    from .detection import DetectorSettings

    det: dict[str, Any] = {}
    for f in fields(DetectorSettings):
        if dt_.has(f.name):
            det[f.name] = dt_.raw(f.name)
    det["noise_current"] = dt_.number("noise_current", 0.1, nonnegative=True)
    det["noise_speed"] = dt_.number("noise_speed", 0.02, nonnegative=True)
    try:
        DetectorSettings(**{k: v for k, v in det.items() if not k.startswith("noise_")})
    except (ParameterError, TypeError) as exc:
        raise ParameterError(f"{source_name}: detector: {exc}") from exc
    dt_.finish()

    st = top.table("success", {})
    success = {"final_error": st.number("final_error", 0.5, positive=True),
               "max_error": st.number("max_error", 2.0, positive=True),
               "max_cross_track": st.number("max_cross_track", None, positive=True),
               "max_heading_deviation": st.number("max_heading_deviation", None,
                                                  positive=True)}
    st.finish()
    top.finish()

    # Expand.
    def make_inputs(fs, tm, kind, alloc, hm, delay, cur, unc, strat=None,
                    setting=settings[0]) -> dict:
        k, opts, label = kind
        if strat is not None:
            alloc = STRATEGIES[strat].allocator["name"]
        inp = {"fault_set": list(fs), "fault_time_s": float(tm) if fs else None,
               "kind": k if fs else None, "kind_options": dict(opts) if fs else {},
               "fault_kind": label if fs else "", "allocator": alloc, "health": hm,
               "detection_delay_s": float(delay) if hm == "oracle" and fs else None,
               "ocean_current": [float(x) for x in cur],
               "parameter_uncertainty": float(unc)}
        # Only campaigns that use them carry the new keys, so older run ids stay the same.
        if strat is not None:
            inp["strategy"] = strat
        if setting["label"] or setting["set"]:
            inp["setting"], inp["set"] = setting["label"], list(setting["set"])
        return inp

    combos: list[dict] = []
    if mode == "grid":
        seen: set[str] = set()
        for fs, tm, kind, alloc, hm, delay, cur, unc, strat, setting in itertools.product(
                sets, times or [None], kinds, allocators, health, delays, currents, uncert,
                strategies, settings):
            inp = make_inputs(fs, tm if tm is not None else 0.0, kind, alloc, hm, delay, cur,
                              unc, strat, setting)
            key = json.dumps(inp, sort_keys=True)
            if key not in seen:  # detector runs ignore the delay; fault-free runs the rest
                seen.add(key)
                combos.append(inp)
    else:
        for k in range(samples):
            rng = np.random.default_rng([seed, k, 1])

            def pick(values: Sequence, rng: np.random.Generator = rng) -> Any:
                return values[int(rng.integers(len(values)))]

            tm = (float(rng.uniform(*time_range)) if time_range else pick(times or [0.0]))
            combos.append(make_inputs(pick(sets), tm, pick(kinds), pick(allocators),
                                      pick(health), pick(delays), pick(currents),
                                      pick(uncert), pick(strategies), pick(settings)))

    runs = []
    base_dir_s = str(scen_path.parent)
    for index, inp in enumerate(combos):
        spec = RunSpec(index=index, run_id=_run_id(index, inp), seed=_seed_for(seed, index),
                       inputs=inp, scenario=base_doc, base_dir=base_dir_s, detector=det,
                       success=success, stagger=stagger, source=source_name)
        _build_scenario(spec)  # validate every run before anything runs
        runs.append(spec)
    if not runs:
        raise ParameterError(f"{source_name}: the campaign has no runs")
    return Campaign(name=name, description=description, file=file, mode=mode, seed=seed,
                    runs=tuple(runs))


def _first_line(exc: BaseException) -> str:
    text = str(exc).strip()
    return text.splitlines()[0] if text else ""


def _is_number(v: Any) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool)


# ---------------------------------------------------------------------------------------
# One run
# ---------------------------------------------------------------------------------------
def _build_scenario(spec: RunSpec):
    """The run's scenario (faults, allocator, current replaced); validates the inputs."""
    from .scenario import apply_overrides, parse_scenario

    inp = spec.inputs
    doc = copy.deepcopy(spec.scenario)
    if inp.get("set"):
        try:
            doc = apply_overrides(doc, inp["set"])
        except ParameterError as exc:
            raise ParameterError(f"{spec.source}: setting {inp['setting']!r}: {exc}") from exc
    faults = []
    for j, name in enumerate(inp["fault_set"]):
        entry = {"thruster": name, "time": inp["fault_time_s"] + j * spec.stagger,
                 "kind": inp["kind"], **inp["kind_options"]}
        if inp["detection_delay_s"]:
            entry["detection_delay"] = inp["detection_delay_s"]
        faults.append(entry)
    doc["faults"] = faults
    if inp.get("strategy"):
        from .strategy import STRATEGIES

        strat = STRATEGIES[inp["strategy"]]
        doc["allocator"] = copy.deepcopy(strat.allocator)
        doc["guidance"] = copy.deepcopy(strat.guidance)
    elif doc.get("allocator", {}).get("name") != inp["allocator"]:
        doc["allocator"] = {"name": inp["allocator"]}
    doc.setdefault("environment", {})["current"] = inp["ocean_current"]
    try:
        return parse_scenario(doc, source_name=f"{spec.source} run {spec.run_id}",
                              base_dir=Path(spec.base_dir))
    except ParameterError as exc:
        raise ParameterError(f"{spec.source}: run {spec.run_id} "
                             f"({_describe_inputs(inp)}): {exc}") from exc


def _describe_inputs(inp: dict) -> str:
    fs = "+".join(inp["fault_set"]) or "no fault"
    return (f"{fs} {inp['fault_kind']} at {inp['fault_time_s']} s, {inp['allocator']}, "
            f"{inp['health']}")


def perturb_vehicle(vehicle: Vehicle, uncertainty: float, seed: int) -> Vehicle:
    """A copy of ``vehicle`` with its coefficients drawn about their nominal values.

    Added mass, linear and quadratic damping (each of the six), and each thruster's
    ``Tnn`` and ``Qnn``, are multiplied by ``1 + uncertainty z`` with ``z`` standard normal,
    clipped at +-2, drawn from ``numpy.random.default_rng(seed)``. Mass, inertia and geometry
    are kept (they are measured, not identified).

    Parameters
    ----------
    vehicle : Vehicle
        Nominal vehicle.
    uncertainty : float
        Relative standard deviation [-], at most 0.3.
    seed : int
        Seed of the draws.

    Returns
    -------
    Vehicle
        The perturbed plant (``vehicle`` itself when ``uncertainty == 0``).
    """
    if uncertainty == 0:
        return vehicle
    rng = np.random.default_rng(seed)
    m = vehicle.n_thrusters

    def factor(size: int) -> np.ndarray:
        return 1.0 + uncertainty * np.clip(rng.standard_normal(size), -2.0, 2.0)

    p = vehicle.thruster_params
    tp = ThrusterParams(
        Ra=np.broadcast_to(np.asarray(p.Ra, float), (m,)).copy(),
        Km=np.broadcast_to(np.asarray(p.Km, float), (m,)).copy(),
        Jp=np.broadcast_to(np.asarray(p.Jp, float), (m,)).copy(),
        Tnn=np.broadcast_to(np.asarray(p.Tnn, float), (m,)) * factor(m),
        Qnn=np.broadcast_to(np.asarray(p.Qnn, float), (m,)) * factor(m),
        V_max=np.broadcast_to(np.asarray(p.V_max, float), (m,)).copy(),
    )
    return replace(vehicle, added_mass=vehicle.added_mass * factor(6),
                   linear_damping=vehicle.linear_damping * factor(6),
                   quadratic_damping=vehicle.quadratic_damping * factor(6), thruster_params=tp)


def _empty_row(spec: RunSpec) -> dict[str, Any]:
    inp = spec.inputs
    cur = inp["ocean_current"]
    row = dict.fromkeys(COLUMNS)
    row.update({
        "run_id": spec.run_id, "index": spec.index, "seed": spec.seed,
        "fault_set": "+".join(inp["fault_set"]), "n_faults": len(inp["fault_set"]),
        "fault_time_s": inp["fault_time_s"], "fault_kind": inp["fault_kind"],
        "allocator": inp["allocator"], "health": inp["health"],
        "detection_delay_s": inp["detection_delay_s"], "current_north_m_s": cur[0],
        "current_east_m_s": cur[1], "current_down_m_s": cur[2],
        "parameter_uncertainty": inp["parameter_uncertainty"], "error": "",
        "strategy": inp.get("strategy") or "", "setting": inp.get("setting", ""),
    })
    return row


def execute_run(spec: RunSpec) -> dict[str, Any]:
    """Run one campaign run; never raises: a failure is returned as a row with its error.

    Parameters
    ----------
    spec : RunSpec
        The run.

    Returns
    -------
    dict
        The table row (keys :data:`COLUMNS`): ``status`` is ``"ok"`` or ``"error"``.
    """
    row = _empty_row(spec)
    t0 = time.perf_counter()
    try:
        row.update(_simulate_run(spec))
        row["status"] = "ok"
    except Exception as exc:  # noqa: BLE001 -- a failed run is data, not a crash
        row["status"] = "error"
        row["success"] = False
        row["error"] = f"{type(exc).__name__}: {_first_line(exc)}"
    row["wall_time_s"] = time.perf_counter() - t0
    return row


def _simulate_run(spec: RunSpec) -> dict[str, Any]:
    from .detection import DetectorHealthEstimator, DetectorSettings, SensorNoise

    scenario = _build_scenario(spec)
    inp = spec.inputs
    allocator = scenario.make_allocator()  # built on the nominal model
    plant = perturb_vehicle(scenario.vehicle, inp["parameter_uncertainty"], spec.seed)
    kwargs: dict[str, Any] = {}
    estimator = None
    if inp["health"] == "detector":
        settings = DetectorSettings(**{k: v for k, v in spec.detector.items()
                                       if not k.startswith("noise_")})
        noise = SensorNoise(spec.detector["noise_current"], spec.detector["noise_speed"],
                            seed=spec.seed)
        estimator = DetectorHealthEstimator(settings, noise,
                                            params=scenario.vehicle.thruster_params)
        kwargs["health_estimator"] = estimator
    result = replace(scenario, vehicle=plant).run(allocator=allocator, **kwargs)
    met = result.metrics()
    out: dict[str, Any] = {
        "final_position_error_m": met["final_position_error_m"],
        "max_position_error_m": met["max_position_error_norm_m"],
        "rms_position_error_m": float(math.sqrt(sum(v**2 for v in met["rms_error_m"].values()))),
        "max_abs_heading_error_rad": met["max_abs_heading_error_rad"],
        "saturated_time_s": met["saturated_time_s"],
        "energy_J": met["energy_J"],
        "max_cross_track_m": met.get("max_cross_track_m"),
        **{f"max_abs_error_{a}_m": met["max_abs_error_m"][a] for a in "xyz"},
    }
    t_fault = inp["fault_time_s"] if inp["fault_set"] else None
    if t_fault is not None and t_fault < result.t[-1]:
        after = result.window(t_fault, float(result.t[-1])).metrics()
        out["max_position_error_after_fault_m"] = after["max_position_error_norm_m"]
        out["max_heading_deviation_after_fault_rad"] = after["max_abs_heading_error_rad"]
    else:
        out["max_position_error_after_fault_m"] = out["max_position_error_m"]
        out["max_heading_deviation_after_fault_rad"] = out["max_abs_heading_error_rad"]
    if estimator is not None:
        names = scenario.vehicle.thruster_names
        faulty = {scenario.vehicle.thruster_index(n): inp["fault_time_s"] + j * spec.stagger
                  for j, n in enumerate(inp["fault_set"])}
        dets = estimator.detections
        true = [d for d in dets if d.thruster in faulty and d.time >= faulty[d.thruster]]
        out["detections"] = "; ".join(
            f"{names[d.thruster]} {d.kind if d.kind != 'unknown' else '/'.join(d.candidates)}"
            f" at {d.time:.1f} s" for d in dets)
        out["first_detection_delay_s"] = (min(d.time - faulty[d.thruster] for d in true)
                                          if true else None)
        out["missed_detections"] = len(set(faulty) - {d.thruster for d in true})
        out["false_alarms"] = len(dets) - len(true)
    else:
        out["detections"] = ""
    ok = (out["final_position_error_m"] <= spec.success["final_error"]
          and out["max_position_error_after_fault_m"] <= spec.success["max_error"])
    if spec.success.get("max_cross_track") is not None:
        ok = ok and out["max_cross_track_m"] <= spec.success["max_cross_track"]
    if spec.success.get("max_heading_deviation") is not None:
        ok = ok and (out["max_heading_deviation_after_fault_rad"]
                     <= spec.success["max_heading_deviation"])
    out["success"] = bool(ok)
    return out


# ---------------------------------------------------------------------------------------
# Running a campaign
# ---------------------------------------------------------------------------------------
@dataclass
class CampaignResult:
    """What :func:`run_campaign` did.

    Attributes
    ----------
    campaign : Campaign
        The campaign.
    rows : list of dict
        Every finished row (this call's and resumed ones), in index order.
    ran : int
        Runs executed by this call.
    resumed : int
        Rows taken from an earlier, interrupted call.
    failed : int
        Rows with ``status == "error"``.
    wall_time_s : float
        Wall time of this call [s].
    files : list of pathlib.Path
        Files written.
    complete : bool
        Whether every run of the campaign has a row.
    """

    campaign: Campaign
    rows: list[dict]
    ran: int = 0
    resumed: int = 0
    failed: int = 0
    wall_time_s: float = 0.0
    files: list[Path] = field(default_factory=list)
    complete: bool = False


def read_rows(path: str | Path) -> list[dict]:
    """Rows of a ``runs.jsonl`` file; a truncated last line (an interrupted write) is skipped.

    Parameters
    ----------
    path : str or pathlib.Path
        The file.

    Returns
    -------
    list of dict
    """
    rows = []
    path = Path(path)
    if not path.exists():
        return rows
    lines = path.read_text().splitlines()
    for k, line in enumerate(lines):
        if not line.strip():
            continue
        try:
            rows.append(json.loads(line))
        except json.JSONDecodeError as exc:
            if k == len(lines) - 1:
                continue  # cut off mid-write by an interruption: that run is redone
            raise ParameterError(f"{path}: line {k + 1} is not valid JSON ({exc}); the file "
                                 "is damaged -- use --overwrite to start over") from exc
    return rows


def _connect(scheduler: str, timeout: float):
    """A client of the scheduler at ``scheduler``, or one clear :class:`ParameterError`."""
    import socket

    try:
        from distributed import Client
        from distributed.comm.addressing import parse_address, parse_host_port
    except ImportError as exc:  # pragma: no cover - dask is in the test extra
        raise ParameterError("--scheduler needs dask.distributed: pip install "
                             "'auvctl[dask]'") from exc
    hint = ("check the address, or start a scheduler with 'dask scheduler' and workers "
            "with 'dask worker ADDRESS'")
    try:
        scheme, location = parse_address(scheduler)
        if scheme in ("tcp", "tls"):
            host, port = parse_host_port(location)
    except (ValueError, TypeError) as exc:
        raise ParameterError(f"--scheduler {scheduler}: not a scheduler address "
                             f"({_first_line(exc)}); expected e.g. tcp://host:8786") from exc
    try:
        if scheme in ("tcp", "tls"):
            # Fail fast and quietly on a closed port before a Client exists.
            socket.create_connection((host, port), timeout=timeout).close()
        return Client(scheduler, timeout=timeout, set_as_default=False)
    except (OSError, TimeoutError) as exc:
        raise ParameterError(f"--scheduler {scheduler}: no Dask scheduler answered within "
                             f"{timeout:g} s ({type(exc).__name__}: {_first_line(exc)}); "
                             f"{hint}") from exc


def run_campaign(
    campaign: Campaign,
    out: str | Path,
    *,
    workers: int | None = None,
    scheduler: str | Any | None = None,
    resume: bool = False,
    overwrite: bool = False,
    retry_failed: bool = False,
    progress: bool = False,
    connect_timeout: float = 10.0,
    on_row: Callable[[dict], None] | None = None,
) -> CampaignResult:
    """Run a campaign, appending each finished row to ``out/runs.jsonl``.

    Parameters
    ----------
    campaign : Campaign
        The campaign.
    out : str or pathlib.Path
        Output folder (created).
    workers : int, optional
        Local worker processes (default: the number of CPUs); 1 runs in this process.
        Ignored with ``scheduler``.
    scheduler : str or distributed.Client, optional
        Address of a Dask scheduler (``"tcp://host:8786"``), or a connected client: the runs
        go to its workers instead of local processes.
    resume : bool, default False
        Continue an interrupted campaign in ``out``: runs already in ``runs.jsonl`` are
        not redone.
    overwrite : bool, default False
        Discard earlier results in ``out`` and start over.
    retry_failed : bool, default False
        With ``resume``, redo the runs recorded as failed.
    progress : bool, default False
        Show a tqdm progress bar on standard error.
    connect_timeout : float, default 10
        How long to wait for the scheduler [s].
    on_row : callable, optional
        Called with each new row after it is saved.

    Returns
    -------
    CampaignResult

    Raises
    ------
    OutputExistsError
        If ``out`` holds results and neither ``resume`` nor ``overwrite`` is given.
    ParameterError
        If ``out`` holds the results of a different campaign (with ``resume``), or the
        scheduler cannot be reached. Raised before anything in ``out`` is changed.
    KeyboardInterrupt
        Passed on after the finished rows are saved and the table is written.
    """
    wall0 = time.perf_counter()
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise OutputExistsError(f"{out} exists and is not a folder")
    jsonl = out / JSONL
    manifest = out / MANIFEST
    has_results = jsonl.exists() or manifest.exists()
    if has_results and not (resume or overwrite):
        raise OutputExistsError(f"{out} already holds campaign results ({JSONL}); pass "
                                "--resume to continue them or --overwrite to start over")
    done: dict[str, dict] = {}
    if resume and not overwrite and has_results:
        if manifest.exists():
            old = json.loads(manifest.read_text())
            if old.get("fingerprint") != campaign.fingerprint():
                raise ParameterError(
                    f"{out}: the results there are of a different campaign "
                    f"({old.get('name')!r}, {old.get('runs')} runs) than "
                    f"{campaign.name!r} ({len(campaign)} runs); use another --out, or "
                    "--overwrite to discard them")
        ids = {r.run_id for r in campaign.runs}
        for row in read_rows(jsonl):
            if row.get("run_id") not in ids:
                raise ParameterError(f"{jsonl}: run {row.get('run_id')!r} is not in campaign "
                                     f"{campaign.name!r}; use another --out, or --overwrite")
            if retry_failed and row.get("status") == "error":
                continue
            done[row["run_id"]] = row
    todo = [r for r in campaign.runs if r.run_id not in done]

    client = None
    own_client = False
    if scheduler is not None and todo:
        if isinstance(scheduler, str):
            client = _connect(scheduler, connect_timeout)
            own_client = True
        else:
            client = scheduler

    # Only now, with the input valid and the cluster reachable, touch the folder.
    out.mkdir(parents=True, exist_ok=True)
    if overwrite or not resume:
        for name in (JSONL, MANIFEST, f"{TABLE}.csv", f"{TABLE}.parquet", "summary.csv",
                     "summary.md"):
            (out / name).unlink(missing_ok=True)
    if done or retry_failed:
        # Rewrite the log with the rows kept (drops failed rows being retried, a torn line).
        jsonl.write_text("".join(json.dumps(r) + "\n" for r in done.values()))
    manifest.write_text(json.dumps({"name": campaign.name, "file": campaign.file,
                                    "runs": len(campaign), "mode": campaign.mode,
                                    "seed": campaign.seed,
                                    "fingerprint": campaign.fingerprint()}, indent=2) + "\n")

    result = CampaignResult(campaign=campaign, rows=[], resumed=len(done))
    bar = None
    if progress:
        from tqdm import tqdm

        bar = tqdm(total=len(campaign), initial=len(done), desc=campaign.name, unit="run",
                   dynamic_ncols=True)
    fh = jsonl.open("a")

    def record(row: dict) -> None:
        fh.write(json.dumps(_jsonable_row(row)) + "\n")
        fh.flush()
        os.fsync(fh.fileno())
        done[row["run_id"]] = row
        result.ran += 1
        if bar is not None:
            bar.update(1)
            if row["status"] == "error":
                bar.set_postfix_str(f"{sum(r['status'] == 'error' for r in done.values())} "
                                    "failed")
        if on_row is not None:
            on_row(row)

    try:
        if todo and client is not None:
            _run_dask(client, todo, record)
        elif (workers or os.cpu_count() or 1) <= 1 or len(todo) <= 1:
            for spec in todo:  # nothing left to run (a finished campaign resumed) or one run
                record(execute_run(spec))
        else:
            _run_processes(todo, min(workers or os.cpu_count() or 1, len(todo)), record)
    finally:
        fh.close()
        if bar is not None:
            bar.close()
        if own_client and client is not None:
            client.close()
        rows = sorted(done.values(), key=lambda r: r["index"])
        result.rows = rows
        result.failed = sum(r["status"] == "error" for r in rows)
        result.complete = len(rows) == len(campaign)
        result.files = [jsonl, manifest] + write_table(rows, out / TABLE)
        if rows:
            summary = summarize(rows)
            result.files += summary.save(out / "summary")
        result.wall_time_s = time.perf_counter() - wall0
    return result


def _run_processes(todo: list[RunSpec], workers: int, record: Callable[[dict], None]) -> None:
    import multiprocessing
    from concurrent.futures import ProcessPoolExecutor, as_completed
    from concurrent.futures.process import BrokenProcessPool

    # forkserver: workers start from a clean server process that has imported auvctl once
    # (fork from a process with threads -- a progress bar, a Dask client -- is unsafe; spawn
    # would import numpy, scipy and cvxpy in every worker).
    ctx = multiprocessing.get_context("forkserver")
    ctx.set_forkserver_preload(["auvctl.campaign", "auvctl.simulation", "auvctl.detection"])
    pool = ProcessPoolExecutor(max_workers=workers, mp_context=ctx)
    futures = {pool.submit(execute_run, spec): spec for spec in todo}
    try:
        for fut in as_completed(futures):
            try:
                row = fut.result()
            except BrokenProcessPool as exc:
                raise SimulationError(
                    "a campaign worker process died (out of memory, killed, or unable to "
                    "re-import this program's main module -- code piped to python on stdin "
                    "cannot be; use workers=1 there); the runs finished so far are saved -- "
                    "rerun with --resume to continue") from exc
            record(row)
    except BaseException:
        pool.shutdown(wait=False, cancel_futures=True)
        raise
    pool.shutdown(wait=True)


def _run_dask(client: Any, todo: list[RunSpec], record: Callable[[dict], None]) -> None:
    from distributed import as_completed

    futures = {}
    for spec in todo:
        fut = client.submit(execute_run, spec, key=f"auvctl-run-{spec.run_id}", pure=False)
        futures[fut.key] = (fut, spec)
    try:
        for fut in as_completed([f for f, _ in futures.values()], loop=client.loop):
            spec = futures[fut.key][1]
            try:
                row = fut.result()
            except Exception as exc:  # noqa: BLE001 -- e.g. KilledWorker: record, go on
                row = _empty_row(spec)
                row.update(status="error", success=False,
                           error=f"{type(exc).__name__}: {exc}"[:500])
            record(row)
    except BaseException:
        client.cancel([f for f, _ in futures.values()])
        raise


def _jsonable_row(row: dict) -> dict:
    out = {}
    for k in COLUMNS:
        v = row.get(k)
        if isinstance(v, np.generic):
            v = v.item()
        if isinstance(v, float) and not math.isfinite(v):
            v = None
        out[k] = v
    return out


def write_table(rows: Sequence[dict], stem: str | Path) -> list[Path]:
    """Write the result table as ``stem.csv`` (and ``stem.parquet`` if pyarrow is present).

    Parameters
    ----------
    rows : sequence of dict
        Rows with the keys :data:`COLUMNS`.
    stem : str or pathlib.Path
        Path without extension.

    Returns
    -------
    list of pathlib.Path
        The files written.
    """
    stem = Path(stem)
    table = Table(list(COLUMNS), [[_jsonable_row(r)[c] for c in COLUMNS] for r in rows])
    paths = [table.to_csv(stem.with_suffix(".csv"))]
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        return paths
    pq.write_table(pa.Table.from_pylist([_jsonable_row(r) for r in rows]),
                   stem.with_suffix(".parquet"))
    paths.append(stem.with_suffix(".parquet"))
    return paths


_INT_COLUMNS = {"index", "seed", "n_faults", "missed_detections", "false_alarms"}
_STR_COLUMNS = {"run_id", "fault_set", "fault_kind", "allocator", "health", "status", "error",
                "detections", "strategy", "setting"}


def read_table(path: str | Path) -> list[dict]:
    """Read a ``campaign.csv`` back into rows with typed values (numbers, booleans, None).

    Parameters
    ----------
    path : str or pathlib.Path
        The CSV file written by :func:`write_table`.

    Returns
    -------
    list of dict
        One dict per row, keys :data:`COLUMNS`.

    Raises
    ------
    ParameterError
        If the header is not the campaign table's.
    """
    import csv

    path = Path(path)
    with path.open(newline="") as fh:
        reader = csv.reader(fh)
        header = next(reader, [])
        if tuple(header) != COLUMNS:
            raise ParameterError(f"{path}: not a campaign table (expected the columns "
                                 f"{', '.join(COLUMNS[:4])}, ...; got "
                                 f"{', '.join(header[:4])}, ...)")
        rows = []
        for cells in reader:
            row: dict[str, Any] = {}
            for key, cell in zip(header, cells, strict=True):
                if key in _STR_COLUMNS:
                    row[key] = cell
                elif cell == "":
                    row[key] = None
                elif key == "success":
                    row[key] = cell == "True"
                elif key in _INT_COLUMNS:
                    row[key] = int(cell)
                else:
                    row[key] = float(cell)
            rows.append(row)
    return rows


def summarize(rows: Iterable[dict]) -> Table:
    """Summary per fault set and allocator: runs, failures, success rate, worst errors.

    Parameters
    ----------
    rows : iterable of dict
        Campaign rows.

    Returns
    -------
    Table
        Columns: fault set, allocator, runs, failed, success rate [-], max and median of the
        max position error after the fault [m], max final error [m].
    """
    groups: dict[tuple[str, str], list[dict]] = {}
    for r in rows:
        groups.setdefault((r["fault_set"] or "none", r["allocator"]), []).append(r)
    table = Table(["fault set", "allocator", "runs", "failed", "success rate [-]",
                   "max error after fault, max [m]", "max error after fault, median [m]",
                   "final error, max [m]"],
                  caption="Per fault set and allocator, over the other varied inputs: share "
                          "of runs that reach the end of the path (final position error and "
                          "error after the fault within the campaign's limits) and the "
                          "position errors.")

    def order(key: tuple[str, str]) -> tuple:
        fs = key[0]
        return (0 if fs == "none" else len(fs.split("+")), fs, key[1])

    for key in sorted(groups, key=order):
        g = groups[key]
        ok = [r for r in g if r["status"] == "ok"]
        errs = [r["max_position_error_after_fault_m"] for r in ok]
        finals = [r["final_position_error_m"] for r in ok]
        table.add_row([key[0], key[1], len(g), len(g) - len(ok),
                       sum(bool(r["success"]) for r in g) / len(g),
                       max(errs) if errs else math.nan,
                       float(np.median(errs)) if errs else math.nan,
                       max(finals) if finals else math.nan])
    return table
