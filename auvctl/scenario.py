"""Scenario files: everything a closed-loop run needs, in TOML.

A scenario names a vehicle, a path, the controller's gains and limits, an allocator, a fault
schedule, a constant ocean current, the duration and how the loop is sampled. The paper's
two cases ship as ``paper-case1`` and ``paper-case2`` (``auvctl/data/scenarios``; run
``auvctl scenarios`` to list them). A scenario is read through the same strict
:class:`~auvctl.config.TableReader` as the vehicle files: an unknown key, a missing or
mistyped value, a NaN, an unknown thruster, a fault outside the run or an empty path is a
:class:`~auvctl.exceptions.ParameterError` that names the file and the key.

Layout (every key but ``name``, ``vehicle``, ``duration`` and ``path.waypoints`` /
``path.speed`` is optional; units in brackets)::

    name = "my-run"
    description = "free text"
    source = "where the numbers come from"
    vehicle = "paper-auv"           # built-in name, or a .toml path relative to this file
    duration = 500.0                # [s]

    [path]
    waypoints = [[0, 0, 0], [0, 0, 5]]   # NED [m], z down
    speed = 0.06                    # reference speed along the path [m/s]
    holds = [0.0, 10.0]             # wait at each waypoint [s] (default 0)
    heading = 0.0                   # heading reference [rad]
    start_time = 0.0                # when the reference leaves the first waypoint [s]

    [controller]                    # auvctl.controller.ControllerGains; defaults = paper's
    law = "paper"                   # or "reconfigurable-lqr" (auvctl.reconfigurable_lqr):
                                    # then Q (12 x 12 or its diagonal) and R (6 x 6 or its
                                    # diagonal) may be given; the gains below are unused
    k_rho = 0.5                     # [1/s]
    k_theta = 0.5                   # [1/s]
    k_v = 1000.0                    # [N s/m]
    k_w = 1000.0                    # [N m s/rad]
    v_max = 0.3                     # [m/s]
    w_max = 0.2                     # [rad/s]

    [allocator]
    name = "pinv"                   # pinv, pinv-scaled, closed-form, qp, fast-qp
    # any other key is an option of that method (e.g. dof_weights = [1, 1, 1, 1, 1, 0.1]),
    # checked when the file is read (auvctl.allocation.options)

    [guidance]                      # optional; default "path"
    name = "fault-aware"            # path, fault-aware or position-first
                                    # (auvctl.guidance.fault_aware), or waypoint-steps
                                    # (auvctl.guidance.stepping)
    damping_scale = [1, 1, 1, 1, 1, 1]   # error of the guidance's model damping (1 = exact)
    added_mass_scale = [1, 1, 1, 1, 1, 1]   # error of its model added mass (1 = exact)
    turn_adaptation_gain = 0.0      # fault-aware: adaptation of the planned turn (0: off)
    radius = 0.1                    # waypoint-steps: arrival radius [m]

    [simulation]
    control_rate = 10.0             # [Hz]
    substeps = 2                    # RK4 steps per control interval
    integrator = "zoh-exact"        # or "solve_ivp"

    [environment]
    current = [0.0, 0.0, 0.0]       # constant ocean current, NED [m/s]

    [initial]                       # default: at the first waypoint, at rest
    eta = [0, 0, 0, 0, 0, 0]        # [m, rad]
    nu = [0, 0, 0, 0, 0, 0]         # [m/s, rad/s]

    [[faults]]
    thruster = "T4"                 # name, or 1-based number
    time = 100.0                    # [s]
    kind = "total"                  # or "partial" (with effectiveness = 0.3)
    detection_delay = 0.0           # when the allocator learns of it, after the fault [s]
    end_time = 150.0                # optional: when the fault ends [s] (default: never)
    # kinds: see auvctl.faults.FAULT_KINDS (total, partial, dead, lost_propeller, jammed,
    # fouled, damaged_propeller, flooded), each with its own options

Overrides (``auvctl simulate ... --set controller.k_v=500``) are ``key=value`` strings:
``key`` is a dotted path (``faults.0.time`` for the first fault), ``value`` a TOML value
(``500``, ``[0.1, 0, 0]``, ``"qp"``; a bare word is taken as a string). They are applied to
the document before it is read, so they are validated exactly like the file.
"""

from __future__ import annotations

import copy
import tomllib
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field, fields
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .allocation import ALLOCATOR_NAMES, ALLOCATORS, Allocator, make_allocator
from .allocation.options import AllocatorOptions, read_allocator_options
from .config import MAX_MAGNITUDE, TableReader, builtin_names, read_toml, resolve_file
from .controller import CONTROLLER_LAWS, ControllerGains
from .exceptions import InputError, ParameterError
from .faults import FAULT_KINDS, FaultSchedule, ThrusterFault
from .guidance import WaypointPath
from .params import Vehicle, builtin_vehicles, load_vehicle
from .simulation import INTEGRATORS, SimulationOptions, check_run_size, simulate
from .simulation.result import SimulationResult

__all__ = [
    "Scenario",
    "load_scenario",
    "parse_scenario",
    "builtin_scenarios",
    "apply_overrides",
    "parse_override",
]


@dataclass(frozen=True, eq=False)
class Scenario:
    """A validated scenario, ready to run.

    Attributes
    ----------
    name, description, source : str
        Identification and provenance.
    vehicle : Vehicle
    path : WaypointPath
    gains : ControllerGains
    allocator : str
        Allocator name (:data:`auvctl.allocation.ALLOCATOR_NAMES`).
    allocator_options : AllocatorOptions
        The allocator's options, checked for :attr:`allocator`
        (:class:`~auvctl.allocation.options.AllocatorOptions`; a plain dict given here is
        checked and converted once, on construction, and so are the options of another
        method when :func:`dataclasses.replace` changes the allocator).
    faults : FaultSchedule
    ocean_current : (3,) ndarray
        Constant current in NED [m/s].
    duration : float
        [s].
    options : SimulationOptions
    eta0, nu0 : (6,) ndarray or None
        Initial pose [m, rad] and body velocity [m/s, rad/s]; None = the reference's start,
        at rest.
    file : str
        Where the scenario was read from (``""`` if built in code).
    overrides : tuple of str
        The ``key=value`` overrides applied.
    guidance : str
        ``"path"`` or ``"fault-aware"`` (:data:`auvctl.guidance.fault_aware.GUIDANCE_NAMES`).
    guidance_options : dict
        Options of :func:`auvctl.guidance.fault_aware.make_guidance`.
    controller : str
        The control law, one of :data:`auvctl.controller.CONTROLLER_LAWS`: ``"paper"``
        (Eqs. 19-20 with :attr:`gains`) or ``"reconfigurable-lqr"``.
    controller_options : dict
        Options of the law (``Q``, ``R`` of
        :class:`~auvctl.reconfigurable_lqr.ReconfigurableLQR`).
    """

    name: str
    vehicle: Vehicle
    path: WaypointPath
    duration: float
    gains: ControllerGains = field(default_factory=ControllerGains)
    allocator: str = "pinv"
    allocator_options: AllocatorOptions | Mapping[str, Any] = field(default_factory=dict)
    faults: FaultSchedule = field(default_factory=FaultSchedule)
    ocean_current: NDArray[np.float64] = field(default_factory=lambda: np.zeros(3))
    options: SimulationOptions = field(default_factory=SimulationOptions)
    eta0: NDArray[np.float64] | None = None
    nu0: NDArray[np.float64] | None = None
    description: str = ""
    source: str = ""
    file: str = ""
    overrides: tuple[str, ...] = ()
    guidance: str = "path"
    guidance_options: Mapping[str, Any] = field(default_factory=dict)
    controller: str = "paper"
    controller_options: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        opts = self.allocator_options
        if not (isinstance(opts, AllocatorOptions) and opts.method == self.allocator):
            try:
                opts = AllocatorOptions.build(self.allocator, opts,
                                              f"{self.file or self.name}: allocator")
            except InputError as exc:
                raise ParameterError(str(exc)) from exc
            object.__setattr__(self, "allocator_options", opts)

    def make_controller(self, allocator: Allocator) -> Any:
        """Build the scenario's controller (None for ``"paper"``: the paper's law with
        :attr:`gains`, which the simulation runs compiled).

        Parameters
        ----------
        allocator : Allocator
            The allocator of the run (a reconfigurable controller designs through it).

        Raises
        ------
        ParameterError
            For an unknown law or a bad option (the message names it).
        """
        if self.controller == "paper":
            return None
        if self.controller == "reconfigurable-lqr":
            from .reconfigurable_lqr import ReconfigurableLQR

            try:
                return ReconfigurableLQR(self.vehicle, allocator,
                                         period=1.0 / self.options.control_rate,
                                         **dict(self.controller_options))
            except ParameterError as exc:
                raise ParameterError(f"{self.file or self.name}: {exc}") from exc
        raise ParameterError(f"{self.file or self.name}: controller.law: unknown law "
                             f"{self.controller!r}; expected one of "
                             f"{', '.join(CONTROLLER_LAWS)}")

    def make_guidance(self) -> Any:
        """Build the scenario's guidance law (None for ``"path"``).

        Raises
        ------
        ParameterError
            If the guidance does not apply to the vehicle.
        """
        from .guidance import make_guidance

        try:
            options = dict(self.guidance_options)
            if self.guidance == "fault-aware":
                options["k_theta"] = self.gains.k_theta
            return make_guidance(self.guidance, self.path, self.vehicle, **options)
        except ParameterError as exc:
            raise ParameterError(f"{self.file or self.name}: guidance: {exc}") from exc

    def make_allocator(self) -> Allocator:
        """Build the scenario's allocator for its vehicle.

        Raises
        ------
        ParameterError
            If the allocator rejects an option.
        """
        checked = self.__dict__.pop("_checked_allocator", None)
        if checked is not None:
            return checked
        where = f"{self.file or self.name}: allocator"
        options = self.allocator_options.as_kwargs()
        # A rate-limited method bounds the thrust change over one control period: that of
        # the loop it runs in, never an assumed one.
        control_period = 1.0 / self.options.control_rate
        if "period" in ALLOCATORS[self.allocator].accepted():
            given = options.setdefault("period", control_period)
            # a period that is not a number is the allocator's to refuse, with its message
            if (isinstance(given, int | float) and not isinstance(given, bool)
                    and not abs(given - control_period) <= 1e-9 * control_period):
                raise ParameterError(
                    f"{where}: period = {given!r} s differs from the control period "
                    f"1 / simulation.control_rate = {control_period:g} s; the rate limits "
                    "must be those of the loop's period (leave period out to get it)")
        try:
            return make_allocator(self.allocator, self.vehicle, **options)
        except TypeError as exc:
            raise ParameterError(f"{where}: an option is not accepted by {self.allocator!r} "
                                 f"({exc}); options given: "
                                 f"{', '.join(self.allocator_options) or 'none'}") from exc
        except InputError as exc:
            raise ParameterError(f"{where}: {exc}") from exc

    def check_allocator(self) -> None:
        """Build the allocator and try it once (:meth:`Allocator.check`), so that bad
        allocator or solver options fail when the scenario is loaded, not mid-run.

        The allocator built is kept for the first :meth:`make_allocator` call.

        Raises
        ------
        ParameterError
            If the allocator rejects an option or fails on an easy demand.
        """
        alloc = self.make_allocator()
        try:
            alloc.check()
        except InputError as exc:
            raise ParameterError(f"{self.file or self.name}: allocator: {exc}") from exc
        self.__dict__["_checked_allocator"] = alloc

    def check_applies(self, guidance: Any, controller: Any) -> None:
        """Refuse, before flying, a strategy that cannot act in a health state the run will
        declare (with the fault schedule's own declarations, the paper's fault model).

        A guidance or controller with a ``check_applies(health)`` method (the fault-aware
        guidance, the reconfigurable LQR) is asked about the healthy state and the state
        after each declared change; anything else applies everywhere. With a health
        estimator of the caller's the states are not known in advance, and the guidance or
        controller refuses when the estimate reaches one.

        Parameters
        ----------
        guidance, controller : object or None

        Raises
        ------
        NotApplicableError
            Naming the strategy, the vehicle, the fault set and why.
        """
        checks = [getattr(part, "check_applies", None) for part in (guidance, controller)]
        checks = [c for c in checks if c is not None]
        if not checks:
            return
        from .health import OracleHealthEstimator

        estimator = OracleHealthEstimator(self.faults)
        states = [estimator.reset(self.vehicle, 0.0)]
        states += [estimator.update(t, None) for t in estimator.change_times()]
        for health in states:
            for check in checks:
                check(health)

    def run(
        self,
        allocator: Allocator | None = None,
        progress: Callable[[float], None] | None = None,
        **kwargs: Any,
    ) -> SimulationResult:
        """Simulate the scenario (see :func:`auvctl.simulation.simulate`).

        Parameters
        ----------
        allocator : Allocator, optional
            Use this allocator instead of building the scenario's.
        progress : callable, optional
            Progress callback, ``progress(dt)`` [s].
        **kwargs
            Passed on to :func:`~auvctl.simulation.simulate` (e.g. ``health_estimator``,
            or ``controller``, which then replaces the scenario's gains); ``guidance=``
            replaces the scenario's guidance law (a :class:`~auvctl.guidance.Guidance`, or
            None for the path itself).
        """
        alloc = allocator or self.make_allocator()
        meta = {"scenario": self.name, "scenario_file": self.file,
                "scenario_description": self.description, "overrides": list(self.overrides),
                "allocator_options": dict(self.allocator_options)}
        meta.update(kwargs.pop("metadata", {}))
        # A controller of the caller's (or the scenario's own law) replaces the paper's
        # law and its gains.
        if kwargs.get("controller") is None:
            kwargs["controller"] = self.make_controller(alloc)
        gains = None if kwargs.get("controller") is not None else self.gains
        guidance = kwargs.pop("guidance") if "guidance" in kwargs else self.make_guidance()
        if kwargs.get("health_estimator") is None:
            self.check_applies(guidance, kwargs.get("controller"))
        return simulate(
            self.vehicle, self.path if guidance is None else guidance, alloc,
            duration=self.duration, gains=gains,
            faults=self.faults, ocean_current=self.ocean_current, options=self.options,
            eta0=self.eta0, nu0=self.nu0, metadata=meta, progress=progress, **kwargs)


def builtin_scenarios() -> list[str]:
    """Names of the scenarios shipped with auvctl (``auvctl/data/scenarios``)."""
    return builtin_names("scenarios")


def parse_override(text: str) -> tuple[list[str | int], Any]:
    """Split ``"key.path=value"`` into its key path and its TOML value.

    Parameters
    ----------
    text : str
        For example ``"controller.k_v=500"``, ``"faults.0.time=150"`` (or
        ``"faults[0].time=150"``), ``"allocator.name=qp"``, ``"environment.current=[0.1,0,0]"``.

    Returns
    -------
    keys : list of str or int
        The path; list indices as ints.
    value : object
        The parsed value; a value that is not valid TOML is taken as a string.

    Raises
    ------
    ParameterError
        If there is no ``=`` or the key is empty.
    """
    if "=" not in text:
        raise ParameterError(f"override {text!r}: expected key=value, e.g. controller.k_v=500")
    key, raw = text.split("=", 1)
    key = key.strip().replace("[", ".").replace("]", "")
    parts = key.split(".")
    if not key or any(not p for p in parts):
        raise ParameterError(f"override {text!r}: expected a dotted key such as controller.k_v")
    keys: list[str | int] = [int(p) if p.isdigit() else p for p in parts]
    raw = raw.strip()
    try:
        value = tomllib.loads(f"v = {raw}")["v"]
    except tomllib.TOMLDecodeError:
        value = raw
    except RecursionError as exc:
        raise ParameterError(f"--set {text[:60]!r}: the value is nested too deeply") from exc
    return keys, value


def apply_overrides(data: dict[str, Any], overrides: Iterable[str]) -> dict[str, Any]:
    """Return a copy of a scenario document with ``key=value`` overrides applied.

    Tables on the way are created if missing (so a misspelt table becomes an unknown key
    when the document is read). See :func:`parse_override` for the syntax.

    Parameters
    ----------
    data : dict
        The parsed scenario document (not modified).
    overrides : iterable of str
        ``key=value`` strings, applied in order.

    Raises
    ------
    ParameterError
        If a list index is out of range or a key goes through a value that is not a table.
    """
    doc = copy.deepcopy(data)
    for text in overrides:
        keys, value = parse_override(text)
        node: Any = doc
        for depth, k in enumerate(keys):
            last = depth == len(keys) - 1
            where = ".".join(str(x) for x in keys[: depth + 1])
            if isinstance(node, list):
                if not isinstance(k, int) or not 0 <= k < len(node):
                    raise ParameterError(f"override {text!r}: {where}: expected an index "
                                         f"0..{len(node) - 1} into a list of {len(node)}")
                if last:
                    node[k] = value
                else:
                    node = node[k]
            elif isinstance(node, dict):
                k = str(k)
                if last:
                    node[k] = value
                else:
                    node = node.setdefault(k, {})
            else:
                raise ParameterError(f"override {text!r}: "
                                     f"{'.'.join(str(x) for x in keys[:depth])} is a value, "
                                     "not a table")
    return doc


def load_scenario(name_or_path: str | Path, overrides: Iterable[str] = ()) -> Scenario:
    """Load a built-in scenario by name, or a scenario TOML file by path.

    Parameters
    ----------
    name_or_path : str or pathlib.Path
        A name from :func:`builtin_scenarios` or a path.
    overrides : iterable of str, optional
        ``key=value`` overrides (see :func:`apply_overrides`).

    Returns
    -------
    Scenario

    Raises
    ------
    ParameterError
        For a missing file, invalid TOML or any invalid value; the message names the file and
        the key.

    Examples
    --------
    >>> from auvctl.scenario import load_scenario
    >>> s = load_scenario("paper-case2")
    >>> [f.describe() for f in s.faults.faults]
    ['T4 total at 100 s', 'T1 total at 200 s']
    """
    path = resolve_file("scenarios", name_or_path)
    overrides = tuple(overrides)
    data = apply_overrides(read_toml(path), overrides)
    source = path.name + (" (with override " + ", ".join(overrides) + ")" if overrides else "")
    return parse_scenario(data, source_name=source, base_dir=path.parent, file=str(path),
                          overrides=overrides)


def parse_scenario(
    data: dict[str, Any], source_name: str = "<scenario>", base_dir: Path | None = None,
    file: str = "", overrides: tuple[str, ...] = (),
) -> Scenario:
    """Build a :class:`Scenario` from a parsed TOML document.

    Parameters
    ----------
    data : dict
        The document.
    source_name : str
        Name used in error messages.
    base_dir : pathlib.Path, optional
        Folder against which a relative vehicle path is resolved.
    file, overrides
        Recorded in the scenario.
    """
    top = TableReader(data, source_name)
    name = top.string("name")
    description = top.string("description", "")
    source = top.string("source", "")
    vehicle_ref = top.string("vehicle", "paper-auv")
    duration = top.number("duration", positive=True)

    try:
        if vehicle_ref in builtin_vehicles() or base_dir is None:
            vehicle = load_vehicle(vehicle_ref)
        else:
            vp = Path(vehicle_ref)
            vehicle = load_vehicle(vp if vp.is_absolute() else base_dir / vp)
    except ParameterError as exc:
        raise ParameterError(f"{top.where('vehicle')}: {exc}") from exc

    pt = top.table("path")
    raw_wp = pt.raw("waypoints")
    if not isinstance(raw_wp, list):
        raise pt.error("waypoints", "a list of [x, y, z] points [m]", raw_wp)
    if not raw_wp:
        raise ParameterError(f"{pt.where('waypoints')}: the path is empty; expected at least "
                             "one [x, y, z] waypoint [m]")
    for i, w in enumerate(raw_wp):
        if (not isinstance(w, list) or len(w) != 3
                or any(isinstance(x, bool) or not isinstance(x, int | float) for x in w)):
            raise pt.error(f"waypoints[{i}]", "a point [x, y, z] of 3 numbers [m]", w)
    try:
        wp = np.array(raw_wp, dtype=float)
    except OverflowError:  # an integer beyond the float range
        raise pt.error("waypoints", "finite coordinates [m]", raw_wp) from None
    if not np.all(np.isfinite(wp)):
        raise pt.error("waypoints", "finite coordinates [m]", raw_wp)
    if np.any(np.abs(wp) > MAX_MAGNITUDE):
        raise pt.error("waypoints", f"coordinates of magnitude <= {MAX_MAGNITUDE:g} m", raw_wp)
    speed = pt.number("speed", positive=True)
    holds = pt.vector("holds", len(wp), None)
    if holds is not None and np.any(holds < 0):
        raise pt.error("holds", "non-negative times [s]", holds.tolist())
    heading = pt.number("heading", 0.0)
    start_time = pt.number("start_time", 0.0, nonnegative=True)
    pt.finish()
    path = WaypointPath(wp, speed=speed, holds=holds, heading=heading, start_time=start_time)

    ct = top.table("controller", {})
    law = ct.string("law", "paper", choices=CONTROLLER_LAWS)
    controller_options: dict[str, Any] = {}
    for key in ("Q", "R"):
        if ct.has(key):
            if law != "reconfigurable-lqr":
                raise ParameterError(f"{ct.where(key)}: the LQR weight {key} is an option of "
                                     f"law = \"reconfigurable-lqr\", not of law = {law!r}")
            controller_options[key] = ct.raw(key)
    defaults = ControllerGains()
    try:
        gains = ControllerGains(**{f.name: ct.number(f.name, getattr(defaults, f.name),
                                                     positive=True)
                                   for f in fields(ControllerGains)})
    except ParameterError as exc:
        text = str(exc)
        raise (exc if text.startswith(source_name) else
               ParameterError(f"{source_name}: {text}")) from exc
    ct.finish()

    at = top.table("allocator", {})
    allocator = at.string("name", "pinv", choices=ALLOCATOR_NAMES)
    allocator_options = read_allocator_options(at, allocator)
    at.finish()

    gt = top.table("guidance", {})
    from .guidance import GUIDANCE_NAMES

    guidance = gt.string("name", "path", choices=GUIDANCE_NAMES)
    guidance_options: dict[str, Any] = {}
    if gt.has("damping_scale"):
        guidance_options["damping_scale"] = gt.vector("damping_scale", 6, positive=True)
    if gt.has("added_mass_scale"):
        guidance_options["added_mass_scale"] = gt.vector("added_mass_scale", 6, positive=True)
    if gt.has("speed"):
        guidance_options["speed"] = gt.number("speed", positive=True)
    if gt.has("radius"):
        guidance_options["radius"] = gt.number("radius", positive=True)
    if gt.has("turn_adaptation_gain"):
        guidance_options["turn_adaptation_gain"] = gt.number("turn_adaptation_gain",
                                                             nonnegative=True)
    gt.finish()

    st = top.table("simulation", {})
    so = SimulationOptions()
    try:
        options = _simulation_options(st, so)
        check_run_size(duration, options)
    except ParameterError as exc:
        text = str(exc)
        raise (exc if text.startswith(source_name) else
               ParameterError(f"{source_name}: simulation: {text}")) from exc
    st.finish()



    et = top.table("environment", {})
    current = et.vector("current", 3, [0.0, 0.0, 0.0])
    et.finish()

    it = top.table("initial", {})
    eta0 = it.vector("eta", 6, None)
    nu0 = it.vector("nu", 6, None)
    it.finish()

    faults = []
    for entry in top.tables("faults", []):
        raw_thruster = entry.raw("thruster")
        if isinstance(raw_thruster, bool) or not isinstance(raw_thruster, str | int):
            raise entry.error("thruster", "a thruster name such as \"T4\" or a whole "
                              "1-based number such as 4", raw_thruster)
        try:
            index = vehicle.thruster_index(raw_thruster)
        except ParameterError as exc:
            raise ParameterError(f"{entry.where('thruster')}: {exc}") from exc
        time_s = entry.number("time", nonnegative=True)
        if time_s > duration:
            raise ParameterError(
                f"{entry.where('time')}: the fault at {time_s:g} s is after the end of the "
                f"run ({duration:g} s); expected a time in [0, {duration:g}] s")
        kind = entry.string("kind", "total", choices=tuple(FAULT_KINDS))
        opts = {k: entry.number(k, v) for k, v in FAULT_KINDS[kind].options.items()}
        delay = entry.number("detection_delay", 0.0, nonnegative=True)
        end_time = entry.number("end_time") if entry.has("end_time") else None
        entry.finish()
        try:
            faults.append(ThrusterFault(index, time_s, kind, opts, delay, end_time))
        except ParameterError as exc:
            raise ParameterError(f"{entry.where('kind')}: {exc}") from exc
    top.finish()

    scenario = Scenario(
        name=name, description=description, source=source, vehicle=vehicle, path=path,
        duration=duration, gains=gains, allocator=allocator,
        allocator_options=allocator_options, faults=FaultSchedule(tuple(faults)),
        ocean_current=current, options=options, eta0=eta0, nu0=nu0, file=file or source_name,
        overrides=overrides, guidance=guidance, guidance_options=guidance_options,
        controller=law, controller_options=controller_options,
    )
    if law != "paper":  # a bad LQR weight fails here, naming the weight
        from .reconfigurable_lqr import check_weights

        try:
            check_weights(controller_options.get("Q"), controller_options.get("R"), vehicle,
                          where=ct.where("").rstrip("."))
        except ParameterError as exc:
            raise ParameterError(str(exc) if str(exc).startswith(source_name)
                                 else f"{source_name}: {exc}") from exc
    scenario.make_guidance()  # a guidance that does not apply to the vehicle fails here
    scenario.check_allocator()
    return scenario


def _simulation_options(st: TableReader, so: SimulationOptions) -> SimulationOptions:
    """The ``[simulation]`` table as :class:`SimulationOptions` (defaults from ``so``)."""
    return SimulationOptions(
        control_rate=st.number("control_rate", so.control_rate, positive=True),
        substeps=st.integer("substeps", so.substeps, minimum=1),
        integrator=st.string("integrator", so.integrator, choices=INTEGRATORS),
        rtol=st.number("rtol", so.rtol, positive=True),
        atol=st.number("atol", so.atol, positive=True),
        max_speed=st.number("max_speed", so.max_speed, positive=True),
        max_rate=st.number("max_rate", so.max_rate, positive=True),
        max_pitch=st.number("max_pitch", so.max_pitch, positive=True, maximum=1.57),
        max_steps=st.integer("max_steps", so.max_steps, minimum=1),
    )
