"""One campaign run: what it is (:class:`RunSpec`), the scenario it becomes, and its row.

A run is the campaign's base :class:`~auvctl.scenario.Scenario` (already parsed and
validated) with its faults, allocator and ocean current replaced
(:func:`dataclasses.replace`), simulated on a plant whose coefficients may be drawn about the
model (:func:`~auvctl.campaign.perturb.perturb_vehicle`), with the oracle or the
current-based detector as the allocator's health estimate. The base scenario's
``[allocator]`` options (weights, ``dof_weights``, solver settings) go to every run's
allocator when the campaign varies allocators; under a strategy (``[axes] strategies``)
the strategy names its allocator *and* its options, which replace the base scenario's
(an option of one allocator need not suit another), as they replace its guidance.
:func:`execute_run` never raises: a run that fails is a row with its error.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from ..exceptions import ParameterError
from ..faults import FaultSchedule, ThrusterFault
from ..scenario import Scenario
from .perturb import perturb_vehicle
from .rows import RunRow

__all__ = ["RunSpec", "run_scenario", "execute_run", "failed_row", "first_line",
           "fault_times", "check_fault_time", "run_faults"]


@dataclass(frozen=True)
class RunSpec:
    """Everything one run needs (picklable: it goes to worker processes and Dask workers).

    Attributes
    ----------
    index : int
        Position in the campaign (0-based).
    run_id : str
        ``"<index>-<hash of the inputs>"``; the key of the row in ``runs.jsonl``.
    seed : int
        The run's seed (parameter draws, sensor noise).
    inputs : dict
        The varied values as the campaign file gives them (they name the run:
        :attr:`run_id` hashes them, and the row repeats them): ``fault_set`` (thruster
        names), ``fault_time_s``, ``kind``,
        ``kind_options``, ``fault_kind`` (label), ``allocator``, ``health``,
        ``detection_delay_s``, ``ocean_current`` [m/s], ``parameter_uncertainty``; and,
        where the campaign uses them, ``strategy`` and ``setting`` (the label; the setting's
        overrides are already in ``scenario``).
    scenario : Scenario
        The base scenario with the campaign's overrides applied, without faults (each run
        sets its own).
    detector : dict
        Detector settings (``DetectorSettings`` fields) and ``noise_current`` [A],
        ``noise_speed`` [rps].
    success : dict
        ``final_error`` and ``max_error`` [m]; ``max_cross_track`` [m] and
        ``max_heading_deviation`` [rad], or None.
    stagger : float
        Time between successive faults of the set [s].
    source : str
        Campaign file name, for error messages.
    campaign_id : str
        The campaign's identity (:mod:`auvctl.campaign.identity`); with ``run_id`` it
        names the run's Dask task, so runs of different campaigns never share a key.
    faults : FaultSchedule
        The run's faults, typed and checked once when the campaign is read
        (:func:`run_faults`); what the run flies.
    fault_time : float or None
        The run's fault time [s] (its first fault's), None for a fault-free run.
    """

    index: int
    run_id: str
    seed: int
    inputs: dict
    scenario: Scenario
    detector: dict
    success: dict
    stagger: float = 0.0
    source: str = "<campaign>"
    campaign_id: str = ""
    faults: FaultSchedule = field(default_factory=FaultSchedule)
    fault_time: float | None = None

    @property
    def task_key(self) -> str:
        """The run's Dask task key: ``auvctl-<campaign identity>-<run id>``."""
        return f"auvctl-{self.campaign_id or 'noid'}-{self.run_id}"


def first_line(exc: BaseException) -> str:
    """The first line of an exception's message (``""`` if it has none).

    Parameters
    ----------
    exc : BaseException
        The exception.
    """
    text = str(exc).strip()
    return text.splitlines()[0] if text else ""


def _describe_inputs(inp: dict, fault_time: float | None) -> str:
    fs = "+".join(inp["fault_set"]) or "no fault"
    return (f"{fs} {inp['fault_kind']} at {fault_time} s, {inp['allocator']}, "
            f"{inp['health']}")


def check_fault_time(t: float, duration: float, what: str) -> float:
    """``t`` if it is a time within a run of ``duration`` seconds, else a ParameterError.

    The one check of a fault time in a campaign: the file's ``times`` and every run's
    staggered faults go through it.

    Parameters
    ----------
    t : float
        The time [s].
    duration : float
        The run's length [s].
    what : str
        What the time is, for the message.
    """
    if not 0 <= t <= duration:
        raise ParameterError(f"{what} at {t:g} s is outside the run; expected a time in "
                             f"[0, {duration:g}] s")
    return t


def run_faults(scenario: Scenario, inputs: dict, stagger: float,
               where: str) -> tuple[FaultSchedule, float | None]:
    """A campaign run's faults, read once from its inputs when the campaign is read.

    One fault per thruster of ``inputs["fault_set"]``, the first at
    ``inputs["fault_time_s"]`` and the others ``stagger`` apart in the order of the set (the
    one place that formula is written), each with the run's kind, options and oracle delay
    and checked by :func:`check_fault_time` against the run's duration.

    Parameters
    ----------
    scenario : Scenario
        The run's base scenario (its vehicle names the thrusters; its duration bounds the
        times).
    inputs : dict
        The run's varied values (:attr:`RunSpec.inputs`).
    stagger : float
        Time between successive faults of the set [s].
    where : str
        The campaign file and run (``"<file>: run <run id>"``), for messages.

    Returns
    -------
    faults : FaultSchedule
    fault_time : float or None
        The first fault's time [s]; None without faults.

    Raises
    ------
    ParameterError
        If a fault is invalid or falls outside the run; the message starts with ``where``
        and the run's inputs.
    """
    if not inputs["fault_set"]:
        return FaultSchedule(), None
    t0 = float(inputs["fault_time_s"])
    where = f"{where} ({_describe_inputs(inputs, t0)})"
    faults = []
    try:
        for j, name in enumerate(inputs["fault_set"]):
            t = check_fault_time(t0 + j * stagger, scenario.duration, f"the fault on {name}")
            faults.append(ThrusterFault(
                thruster=scenario.vehicle.thruster_index(name), time=t, kind=inputs["kind"],
                options=dict(inputs["kind_options"]),
                detection_delay=inputs["detection_delay_s"] or 0.0))
    except ParameterError as exc:
        raise ParameterError(f"{where}: {exc}") from exc
    return FaultSchedule(tuple(faults)), t0


def fault_times(spec: RunSpec) -> dict[int, float]:
    """Thruster index (0-based) to the time of its fault [s] (``{}`` for a fault-free run).

    Parameters
    ----------
    spec : RunSpec
        The run.
    """
    return {f.thruster: f.time for f in spec.faults.faults}


def run_scenario(spec: RunSpec) -> Scenario:
    """The run's scenario: the base scenario with the run's faults, allocator and current.

    Parameters
    ----------
    spec : RunSpec
        The run.

    Returns
    -------
    Scenario
        ``spec.scenario`` with ``faults`` (:attr:`RunSpec.faults`, built and checked when
        the campaign was read), ``allocator`` and ``ocean_current`` replaced; everything
        else, the allocator options included, as in the base scenario -- except under a
        strategy, whose allocator, allocator options, guidance and guidance options replace
        the base scenario's.
    """
    inp = spec.inputs
    base = spec.scenario
    changes: dict[str, Any] = {"allocator": inp["allocator"]}
    if inp.get("strategy"):
        from ..strategy import get_strategy

        strat = get_strategy(inp["strategy"])
        changes = {
            "allocator": strat.allocator["name"],
            "allocator_options": {k: v for k, v in strat.allocator.items() if k != "name"},
            "guidance": strat.guidance["name"],
            "guidance_options": {k: v for k, v in strat.guidance.items() if k != "name"},
            "controller": strat.controller["name"],
            "controller_options": {k: v for k, v in strat.controller.items()
                                   if k != "name"},
        }
    return replace(base, faults=spec.faults,
                   ocean_current=np.array(inp["ocean_current"], dtype=float), **changes)


def _empty_row(spec: RunSpec) -> RunRow:
    inp = spec.inputs
    cur = inp["ocean_current"]
    return RunRow(
        run_id=spec.run_id, index=spec.index, seed=spec.seed,
        fault_set="+".join(inp["fault_set"]), n_faults=len(inp["fault_set"]),
        fault_time_s=spec.fault_time, fault_kind=inp["fault_kind"],
        allocator=inp["allocator"], health=inp["health"],
        detection_delay_s=inp["detection_delay_s"], current_north_m_s=cur[0],
        current_east_m_s=cur[1], current_down_m_s=cur[2],
        parameter_uncertainty=inp["parameter_uncertainty"], error="",
        strategy=inp.get("strategy") or "", setting=inp.get("setting", ""),
    )


def failed_row(spec: RunSpec, exc: BaseException) -> RunRow:
    """The row of a run that could not run: its inputs, ``status = "error"`` and the error.

    Parameters
    ----------
    spec : RunSpec
        The run.
    exc : BaseException
        What went wrong (e.g. a Dask worker killed).
    """
    row = _empty_row(spec)
    row.status, row.success = "error", False
    row.error = f"{type(exc).__name__}: {exc}"[:500]
    return row


def execute_run(spec: RunSpec) -> RunRow:
    """Run one campaign run; never raises: a failure is returned as a row with its error.

    Parameters
    ----------
    spec : RunSpec
        The run.

    Returns
    -------
    RunRow
        Its record: ``status`` is ``"ok"``, ``"stopped"`` (every thruster lost, or declared
        lost, before the end: the metrics cover the run up to then), ``"not applicable"``
        (the strategy refused the vehicle or the fault set) or ``"error"``.
    """
    from ..exceptions import NotApplicableError

    row = _empty_row(spec)
    t0 = time.perf_counter()
    try:
        _simulate_run(spec, row)
        row.status = row.status or "ok"
    except NotApplicableError as exc:  # an outcome, neither a pass nor a crash
        row.status = "not applicable"
        row.success = False
        row.error = first_line(exc)
    except Exception as exc:  # noqa: BLE001 -- a failed run is data, not a crash
        row.status = "error"
        row.success = False
        row.error = f"{type(exc).__name__}: {first_line(exc)}"
    row.wall_time_s = time.perf_counter() - t0
    return row


def _run_parts(spec: RunSpec, scenario: Scenario) -> tuple[Any, dict[str, Any]]:
    """A fresh allocator and the keyword arguments of :meth:`Scenario.run` for one flight
    of the run (the base run and its offset twin are each built alike)."""
    from ..detection import DetectorHealthEstimator, DetectorSettings, SensorNoise

    inp = spec.inputs
    allocator = scenario.make_allocator()  # built on the nominal model
    controller = scenario.make_controller(allocator)  # designed on it too (None: the paper's)
    kwargs: dict[str, Any] = {}
    if controller is not None:
        kwargs["controller"] = controller
    if inp["health"] == "detector":
        settings = DetectorSettings(**{k: v for k, v in spec.detector.items()
                                       if not k.startswith("noise_")})
        noise = SensorNoise(spec.detector["noise_current"], spec.detector["noise_speed"],
                            seed=spec.seed)
        kwargs["health_estimator"] = DetectorHealthEstimator(
            settings, noise, params=scenario.vehicle.thruster_params)
    return allocator, kwargs


def _simulate_run(spec: RunSpec, row: RunRow) -> None:
    from ..success import SuccessCriterion, heading_command, judge, run_offset

    scenario = run_scenario(spec)
    inp = spec.inputs
    plant = perturb_vehicle(scenario.vehicle, inp["parameter_uncertainty"], spec.seed)
    allocator, kwargs = _run_parts(spec, scenario)
    estimator = kwargs.get("health_estimator")
    flown = replace(scenario, vehicle=plant)
    guidance = flown.make_guidance()  # kept: its command is what the heading is judged by
    result = flown.run(allocator=allocator, guidance=guidance, **kwargs)
    met = result.metrics()
    row.final_position_error_m = met["final_position_error_m"]
    row.max_position_error_m = met["max_position_error_norm_m"]
    row.rms_position_error_m = float(math.sqrt(sum(v**2 for v in met["rms_error_m"].values())))
    row.max_abs_heading_error_rad = met["max_abs_heading_error_rad"]
    row.max_abs_pitch_error_rad = met["max_abs_pitch_error_rad"]
    row.max_abs_roll_rad = met["max_abs_roll_rad"]
    row.saturated_time_s = met["saturated_time_s"]
    row.energy_J = met["energy_J"]
    row.max_cross_track_m = met.get("max_cross_track_m")
    row.max_abs_error_x_m, row.max_abs_error_y_m, row.max_abs_error_z_m = (
        met["max_abs_error_m"][a] for a in "xyz")
    if len(result.waypoints) >= 2:
        from ..envelopes import path_error

        pe = np.max(np.abs(path_error(result.eta[:, :3], result.waypoints)), axis=0)
        row.max_abs_path_error_x_m, row.max_abs_path_error_y_m, row.max_abs_path_error_z_m = (
            float(v) for v in pe)
    t_fault = spec.fault_time
    if t_fault is not None and t_fault < result.t[-1]:
        after = result.window(t_fault, float(result.t[-1])).metrics()
        row.max_position_error_after_fault_m = after["max_position_error_norm_m"]
        row.max_heading_deviation_after_fault_rad = after["max_abs_heading_error_rad"]
    else:
        row.max_position_error_after_fault_m = row.max_position_error_m
        row.max_heading_deviation_after_fault_rad = row.max_abs_heading_error_rad
    if estimator is not None:
        names = scenario.vehicle.thruster_names
        faulty = fault_times(spec)
        dets = estimator.detections
        true = [d for d in dets if d.thruster in faulty and d.time >= faulty[d.thruster]]
        row.detections = "; ".join(
            f"{names[d.thruster]} {d.kind if d.kind != 'unknown' else '/'.join(d.candidates)}"
            f" at {d.time:.1f} s" for d in dets)
        row.first_detection_delay_s = (min(d.time - faulty[d.thruster] for d in true)
                                       if true else None)
        row.missed_detections = len(set(faulty) - {d.thruster for d in true})
        row.false_alarms = len(dets) - len(true)
    else:
        row.detections = ""
    # The one criterion (auvctl.success): the path kept, and the heading where controlled.
    criterion = SuccessCriterion.from_dict(spec.success)
    onsets = [f.time for f in scenario.faults.faults]
    command = heading_command(result, guidance)
    verdict = judge(result, criterion, onsets, command=command)
    if criterion.judges_heading and onsets and verdict.path_kept and result.completed:
        allocator2, kwargs2 = _run_parts(spec, scenario)
        offset = run_offset(flown, result, max(onsets), command, allocator=allocator2,
                            **kwargs2)
        verdict = judge(result, criterion, onsets, offset, command=command)
    row.path_kept = verdict.path_kept
    row.heading_verdict = verdict.heading
    row.finish_time_s = verdict.finish_time
    row.max_heading_deviation_rad = verdict.heading_deviation
    if verdict.offset is not None:
        row.offset_heading_change_rad = verdict.offset.median_change
        row.offset_heading_follow_rad = verdict.offset.median_follow
        row.offset_max_cross_track_m = verdict.offset.max_cross_track
    row.success = verdict.success
    if not result.completed:
        row.status, row.success, row.error = "stopped", False, result.stop_reason
