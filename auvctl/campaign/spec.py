"""The campaign file: its layout, its validation, and its expansion into runs.

A campaign file (TOML, read through the strict :class:`~auvctl.config.TableReader`) names a
base scenario and the values to vary. Each run is the base scenario with its faults,
allocator, ocean current, plant-parameter error and health estimate replaced; the runs are
every combination of the values (``mode = "grid"``) or ``samples`` random draws from them
(``mode = "random"``). The base scenario is parsed once; each run
(:class:`~auvctl.campaign.run.RunSpec`) carries it, and is built from it by
:func:`~auvctl.campaign.run.run_scenario`, so the base scenario's ``[allocator]`` options
reach every run of a campaign that varies allocators (a strategy brings its allocator's
options). The whole file, every run included, is validated before anything runs. The
campaign's identity (:mod:`auvctl.campaign.identity`) is computed here too.

Layout (units in brackets; every key but ``name`` and ``scenario`` is optional)::

    name = "horizontal-faults"
    description = "free text"
    scenario = "paper-case1"      # base scenario: built-in name, or a path relative to this file
    set = ["duration=300"]        # key=value overrides of the base scenario
    mode = "grid"                 # "grid" (every combination) or "random"
    samples = 50                  # number of random draws (mode = "random" only)
    seed = 0                      # master seed; run k's seed is derived from (seed, k)
    max_runs = 10000              # refuse a campaign with more runs (DEFAULT_MAX_RUNS)

    [faults]
    thrusters = ["T1", "T2", "T3", "T4"]   # fault sets: every combination of these ...
    sizes = [1, 2]                         # ... with these numbers of thrusters (10 sets)
    sets = [["T4", "T1"]]                  # and/or sets listed one by one
    times = [50.0, 125.0, 200.0]           # fault times [s]; random mode: {min = .., max = ..}
    kinds = ["total"]                      # kinds of auvctl.faults.FAULT_KINDS, or inline
                                           # tables {kind = "partial", effectiveness = 0.3}
    stagger = 0.0                          # [s] between successive faults of one set

    [axes]
    allocators = ["pinv", "qp"]            # auvctl.allocation.ALLOCATOR_NAMES; each gets
                                           # the base scenario's [allocator] options
    ocean_currents = [[0.0, 0.0, 0.0]]     # NED [m/s]
    parameter_uncertainty = [0.0]          # relative sd of the plant's hydrodynamic and
                                           # thruster coefficients about the model [-]
    detection_delays = [0.0]               # oracle: fault to allocator reconfiguration [s]
    health = ["oracle"]                    # "oracle" (the paper's) or "detector"
    strategies = ["paper-pinv", "fault-aware"]   # instead of allocators: allocator and
                                           # guidance together (auvctl.strategy.STRATEGIES),
                                           # with the strategy's allocator options in place
                                           # of the base scenario's; needs fault sets
    settings = [{label = "v_max 0.1", set = ["controller.v_max=0.1"]}]
                                           # swept settings: each a label and overrides of
                                           # the base scenario (as `set`), one run each
    setting_axes = [[{label = "v_max 0.1", set = ["controller.v_max=0.1"]},
                     {label = "v_max 0.3", set = []}],
                    [{label = "w_max 0.05", set = ["controller.w_max=0.05"]}]]
                                           # and/or a grid of settings: every combination
                                           # of one entry per axis (labels joined by ", ")

    [detector]                             # health = "detector": auvctl.detection settings
    sensors = "current+speed"              # and any other DetectorSettings field
    noise_current = 0.1                    # current-sensor noise sd [A]
    noise_speed = 0.02                     # speed-sensor noise sd [rps]

    [success]
    final_error = 0.5                      # reached the end: final position error <= [m]
    max_error = 2.0                        # and max position error after the fault <= [m]
    max_cross_track = 0.5                  # optional: and max distance to the path <= [m]
    max_heading_deviation = 0.5            # optional: and, where the heading is controlled
                                           # (offset test), max |heading - its command|
                                           # from heading_grace after the last fault <= [rad]
    heading_grace = 60.0                   # [s] (auvctl.success.HEADING_GRACE_S)
    finish_by = 480.0                      # optional: within final_error of the last
                                           # waypoint for good by then [s] (default: end)
    # The criterion is auvctl.success.judge: see docs/fault_tolerance.rst.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from typing import Any

import numpy as np

from ..allocation import ALLOCATOR_NAMES
from ..config import TableReader, builtin_names, read_toml, resolve_file
from ..exceptions import ParameterError
from ..faults import FAULT_KINDS, FaultSchedule
from ..scenario import apply_overrides, builtin_scenarios, parse_scenario
from .identity import campaign_settings, identity_of
from .run import RunSpec, check_fault_time, run_faults, run_scenario

__all__ = [
    "DEFAULT_MAX_RUNS",
    "HEALTH_MODES",
    "Campaign",
    "builtin_campaigns",
    "load_campaign",
    "parse_campaign",
]

#: Health-estimate modes of a run.
HEALTH_MODES = ("oracle", "detector")

#: Default largest number of runs in one campaign (the ``max_runs`` key raises it). Each
#: run is a closed-loop simulation of about a second (the paper's 500 s missions) and is
#: checked when the file is loaded, so 10,000 runs are hours of computing on a workstation;
#: a count such as 200,000 is a typo that would otherwise load silently for minutes.
DEFAULT_MAX_RUNS = 10_000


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
    settings : mapping
        Everything the rows depend on, by name (:func:`~auvctl.campaign.identity.
        campaign_settings`): the resolved base scenario and vehicle field by field, the
        axes, seed, detector, success criteria, stagger and code version.
    """

    name: str
    description: str
    file: str
    mode: str
    seed: int
    runs: tuple[RunSpec, ...]
    settings: Mapping[str, Any] = field(default_factory=dict)

    def __len__(self) -> int:
        return len(self.runs)

    @property
    def identity(self) -> str:
        """Hash of :attr:`settings`: equal for campaigns that give the same rows, different
        for any change a row depends on (it names the Dask keys and is checked on resume)."""
        return identity_of(self.settings)

    def fingerprint(self) -> str:
        """The campaign's :attr:`identity` (the name kept from earlier versions)."""
        return self.identity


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

    max_runs = top.integer("max_runs", DEFAULT_MAX_RUNS, minimum=1)
    if mode == "random" and samples > max_runs:
        raise ParameterError(f"{top.where('samples')}: {samples} runs are more than "
                             f"max_runs = {max_runs} (a limit checked before any run is "
                             "built); lower samples or raise max_runs")

    # Base scenario: resolved like `auvctl simulate` resolves it, relative to this file.
    if scenario_ref in builtin_scenarios() or base_dir is None:
        try:
            scen_path = resolve_file("scenarios", scenario_ref)
        except ParameterError as exc:
            raise ParameterError(f"{top.where('scenario')}: {exc}") from exc
    else:
        p = Path(scenario_ref)
        scen_path = p if p.is_absolute() else base_dir / p
        if not scen_path.exists():
            raise ParameterError(f"{top.where('scenario')}: {scenario_ref!r} is neither a "
                                 f"built-in scenario ({', '.join(builtin_scenarios())}) nor "
                                 f"a file ({scen_path} does not exist)")
    try:
        base = parse_scenario(apply_overrides(read_toml(scen_path), overrides),
                              source_name=scen_path.name, base_dir=scen_path.parent,
                              file=str(scen_path), overrides=tuple(overrides))
    except ParameterError as exc:
        raise ParameterError(f"{top.where('scenario')}: {exc}") from exc
    base = replace(base, faults=FaultSchedule())  # each run sets its own faults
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
    if ft.has("sets") and not isinstance(ft.raw("sets"), list):
        raise ft.error("sets", "a list of fault sets, e.g. [['T4', 'T1']]", ft.raw("sets"))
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
            check_fault_time(tm, base.duration, f"{ft.where('times')}: a fault")
        kinds = _kind_entries(ft)
    stagger = ft.number("stagger", 0.0, nonnegative=True)
    ft.finish()

    ax = top.table("axes", {})
    from ..strategy import STRATEGIES

    strategies = _nonempty_list(ax, "strategies", [None])
    if ax.has("strategies") and ax.has("allocators"):
        raise ParameterError(f"{ax.where('strategies')}: give allocators or strategies, not "
                             "both (a strategy names its allocator)")
    for i, sname in enumerate(strategies):
        if sname is not None and (not isinstance(sname, str) or sname not in STRATEGIES):
            raise ax.error(f"strategies[{i}]", "one of " + ", ".join(map(repr, STRATEGIES)),
                           sname)
    if ax.has("strategies") and sets == [()]:
        raise ParameterError(f"{ax.where('strategies')}: a fault-tolerance map needs fault "
                             "sets to fly each strategy through; give [faults] sets, or "
                             "thrusters and sizes")
    settings: list[dict[str, Any]] = [{"label": "", "set": []}]
    bases = {"": base}
    entries = list(_nonempty_list(ax, "settings", None)) if ax.has("settings") else []
    if ax.has("setting_axes"):
        entries += _setting_grid(ax)
    if entries:
        settings, bases = [], {}
        for i, entry in enumerate(entries):
            if not isinstance(entry, dict):
                raise ax.error(f"settings[{i}]", "a table {label = '...', set = [...]}", entry)
            sr = TableReader(entry, source_name, f"axes.settings[{i}]")
            label = sr.string("label")
            sets_ = sr.raw("set")
            if not isinstance(sets_, list) or not all(isinstance(o, str) for o in sets_):
                raise sr.error("set", "a list of 'key=value' strings", sets_)
            sr.finish()
            if label in bases:
                raise sr.error("label", "a label not used by another setting", label)
            try:
                sb = parse_scenario(apply_overrides(read_toml(scen_path),
                                                    [*overrides, *sets_]),
                                    source_name=scen_path.name, base_dir=scen_path.parent,
                                    file=str(scen_path), overrides=(*overrides, *sets_))
            except ParameterError as exc:
                raise ParameterError(f"{ax.where(f'settings[{i}]')} ({label!r}): "
                                     f"{exc}") from exc
            bases[label] = replace(sb, faults=FaultSchedule())
            settings.append({"label": label, "set": list(sets_)})
    allocators = _nonempty_list(ax, "allocators", [base.allocator])
    for i, a in enumerate(allocators):
        if a not in ALLOCATOR_NAMES:
            raise ax.error(f"allocators[{i}]", "one of " + ", ".join(map(repr,
                                                                         ALLOCATOR_NAMES)), a)
    # Every run's allocator gets the base scenario's [allocator] options: build each
    # allocator once now and try it on easy demands, so that an option one of them does not
    # take, or a solver setting that fails, is refused before any run.
    for a in dict.fromkeys(allocators):
        if a != base.allocator:
            try:
                replace(base, allocator=a).check_allocator()
            except ParameterError as exc:
                raise ParameterError(
                    f"{ax.where(f'allocators[{allocators.index(a)}]')}: the base scenario's "
                    f"allocator options ({', '.join(base.allocator_options) or 'none'}) do "
                    f"not suit {a!r}: {exc}") from exc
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
    from ..detection import DetectorSettings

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
                                                  positive=True),
               "heading_grace": st.number("heading_grace", 60.0, nonnegative=True),
               "finish_by": st.number("finish_by", None, positive=True)}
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
        # Only campaigns that use them carry these keys, so other run ids stay the same.
        if strat is not None:
            inp["strategy"] = strat
        if setting["label"] or setting["set"]:
            inp["setting"], inp["set"] = setting["label"], list(setting["set"])
        return inp

    combos: list[dict] = []
    if mode == "grid":
        size = math.prod(len(v) for v in (sets, times or [None], kinds, allocators, health,
                                          delays, currents, uncert))
        if size > max_runs:
            raise ParameterError(f"{source_name}: the grid has up to {size} runs, more than "
                                 f"max_runs = {max_runs} (a limit checked before any run is "
                                 "built); shorten its lists or raise max_runs")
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
    for index, inp in enumerate(combos):
        run_id = _run_id(index, inp)
        base = bases[inp.get("setting", "")]
        # The fault times enter here, typed and checked once for every run.
        faults, fault_time = run_faults(base, inp, stagger, f"{source_name}: run {run_id}")
        spec = RunSpec(index=index, run_id=run_id, seed=_seed_for(seed, index),
                       inputs=inp, scenario=base, detector=det, success=success,
                       stagger=stagger, source=source_name, faults=faults,
                       fault_time=fault_time)
        run_scenario(spec)  # validate every run before anything runs
        runs.append(spec)
    if not runs:
        raise ParameterError(f"{source_name}: the campaign has no runs")
    settings = campaign_settings(bases=bases, runs=[r.inputs for r in runs], seed=seed,
                                 detector=det, success=success, stagger=stagger)
    ident = identity_of(settings)
    runs = [replace(r, campaign_id=ident) for r in runs]
    return Campaign(name=name, description=description, file=file, mode=mode, seed=seed,
                    runs=tuple(runs), settings=settings)


def _setting_grid(ax: TableReader) -> list[dict[str, Any]]:
    """The settings of ``[axes] setting_axes``: every combination of one entry per axis,
    labels joined by ``", "``, overrides concatenated in axis order."""
    axes_ = ax.raw("setting_axes")
    if (not isinstance(axes_, list) or not axes_
            or not all(isinstance(a, list) and a for a in axes_)):
        raise ax.error("setting_axes", "a list of non-empty lists of {label = '...', set = "
                                       "[...]} tables (one list per axis)", axes_)
    for k, a in enumerate(axes_):
        for j, e in enumerate(a):
            if (not isinstance(e, dict) or set(e) != {"label", "set"}
                    or not isinstance(e["label"], str) or not isinstance(e["set"], list)):
                raise ax.error(f"setting_axes[{k}][{j}]", "a table {label = '...', set = "
                                                          "[...]}", e)
    size = math.prod(len(a) for a in axes_)
    if size > DEFAULT_MAX_RUNS:
        raise ax.error("setting_axes", f"at most {DEFAULT_MAX_RUNS} combinations",
                       f"{size} combinations")
    return [{"label": ", ".join(e["label"] for e in combo),
             "set": [o for e in combo for o in e["set"]]}
            for combo in itertools.product(*axes_)]


def _is_number(v: Any) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool)
