"""``auvctl simulate``: run a scenario's closed loop; write the result, its figures and CSV."""

from __future__ import annotations

import argparse
import sys

from .._files import check_name, deferred_signals, staged
from ._common import (
    Progress,
    add_method_argument,
    add_out_argument,
    method_names,
    prepare_out_dir,
    print_json,
    print_written,
)

_OUT_DEFAULT = "out/simulate/<scenario name>"
_FIGURES = ("path", "thrust", "error")


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "simulate",
        help="run a scenario's closed-loop nonlinear simulation (paper Figs. 6-12)",
        description="Run the closed loop of the paper's Fig. 6 -- guidance, controller, "
        "allocator, thruster and vehicle dynamics -- for a scenario (a built-in name such as "
        "paper-case2, or a TOML file; see 'auvctl scenarios'). Writes the time series "
        "(result.npz + result.json, result.csv), the figures in the paper's style "
        "(path, thrust, error) and prints the metrics.",
    )
    p.add_argument("scenario", help="built-in scenario name or path of a scenario TOML file")
    add_method_argument(p, "the scenario's", old=("--allocator",))
    p.add_argument("--set", dest="overrides", metavar="KEY=VALUE", action="append",
                   default=[],
                   help="override a scenario value, e.g. --set controller.k_v=500, "
                        "--set faults.0.time=150, --set environment.current=[0.1,0,0] "
                        "(repeatable; validated like the file)")
    add_out_argument(p, _OUT_DEFAULT)
    p.add_argument("--no-figures", action="store_true",
                   help="skip the figures (write only the result files)")
    p.add_argument("--no-progress", action="store_true",
                   help="no progress on stderr (a bar on a terminal, a line every few "
                        "seconds otherwise; off with --json)")
    p.add_argument("--no-loop-check", action="store_true",
                   help="skip the check of the linearised sampled loop before the run (a "
                        "one-line warning when it is unstable or its margins are small; "
                        "its answer is kept in $AUVCTL_CACHE_DIR, else the user cache "
                        "folder, ~/.cache/auvctl on Linux, so only a scenario's first run "
                        "pays for it)")
    p.add_argument("--json", action="store_true", help="print the metrics as JSON")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from ..scenario import load_scenario

    overrides = list(args.overrides)
    args.method_default = None
    method = method_names(args)
    if len(method) > 1:
        from ..exceptions import InputError

        raise InputError(f"--method: a run has one allocation method, got {len(method)}")
    if method:
        overrides.append(f"allocator.name={method[0]}")
    scenario = load_scenario(args.scenario, overrides)
    allocator = scenario.make_allocator()
    out_arg = (args.out if args.out != _OUT_DEFAULT
               else f"out/simulate/{check_name(scenario.name, 'scenario name')}")
    files = ["result.npz", "result.json", "result.csv"]
    # ESC-driven thrusters: also the PWM commands.
    figures = _FIGURES + (("pwm",) if scenario.vehicle.has_esc else ())
    if not args.no_figures:
        files += [f"{name}.{ext}" for name in figures for ext in ("png", "svg")]
    out = prepare_out_dir(out_arg, files, args.overwrite, what="a simulation")

    warning = None if args.no_loop_check else _loop_warning(scenario)
    if warning:
        import shlex

        cmd = ["auvctl", "linearize", "loop", "--scenario", args.scenario,
               *(x for o in overrides for x in ("--set", o))]
        print(f"auvctl simulate: warning: {warning}; see '{shlex.join(cmd)}'", file=sys.stderr)
    shown = not (args.json or args.no_progress)
    with Progress(f"{scenario.name} ({scenario.allocator})", scenario.duration,
                  "s simulated", enabled=shown) as bar:
        result = scenario.run(allocator=allocator, progress=bar.update)
    # Every file of the run is written into a staging folder and swapped in as a whole:
    # a full disk or a kill leaves the previous run's files, never a mix of two runs.
    with deferred_signals(), staged(out, files) as staging:
        result.save(staging / "result")
        result.to_csv(staging / "result.csv")
        if not args.no_figures:
            from ..plotting._style import save_figure
            from ..plotting.simulation import error_plot, path_plot, pwm_plot, thrust_plot

            save_figure(path_plot(result).figure, staging / "path")
            save_figure(thrust_plot(result), staging / "thrust")
            save_figure(error_plot(result), staging / "error")
            if "pwm" in figures:
                save_figure(pwm_plot(result), staging / "pwm")
    written = [str(out / name) for name in files]

    metrics = result.metrics()

    warnings = list(result.warnings)
    if args.json:
        print_json({"scenario": scenario.name, "allocator": scenario.allocator,
                    "faults": [f.description for f in result.faults],
                    **metrics, "warnings": warnings, "loop_warning": warning,
                    "files": written})
        return 0
    me, rms = metrics["max_abs_error_m"], metrics["rms_error_m"]
    print(f"{scenario.name}: {scenario.duration:g} s with {scenario.allocator} allocation; "
          f"faults: {'; '.join(f.description for f in result.faults) or 'none'}")
    print(f"  max |position error| [m]: x {me['x']:.4f}  y {me['y']:.4f}  z {me['z']:.4f}"
          f"   (RMS x {rms['x']:.4f}  y {rms['y']:.4f}  z {rms['z']:.4f})")
    print(f"  max |heading error| {metrics['max_abs_heading_error_rad']:.3g} rad, "
          f"{heading_reference(result)}")
    print(f"  max |pitch error| {metrics['max_abs_pitch_error_rad']:.3g} rad, max |roll| "
          f"{metrics['max_abs_roll_rad']:.3g} rad")
    if metrics.get("max_cross_track_m") is not None:
        print(f"  max cross-track error (distance to the path) "
              f"{metrics['max_cross_track_m']:.4f} m")
    print(f"  final position error {metrics['final_position_error_m']:.4f} m; any thruster "
          f"saturated for {metrics['saturated_time_s']:g} s; energy "
          f"{metrics['energy_J']:.1f} J")
    print(f"  wall time {metrics['wall_time_s']:.2f} s (real-time factor "
          f"{metrics['real_time_factor']:.0f})")
    if warnings:
        print("warning: this run looks broken: " + "; ".join(warnings))
    print_written(written)
    return 0


def heading_reference(result) -> str:
    """What a run's heading error is measured from, in words: the guidance's command.

    ``max_abs_heading_error_rad`` is ``|psi - psi_ref|``; ``psi_ref`` is the path's
    heading reference under the paper's path guidance, and the heading a fault-aware
    guidance commands after a fault (which may differ from the path's on purpose).
    """
    guidance = str(result.metadata.get("guidance", ""))
    if not guidance or guidance == "WaypointPath":
        return "from the path's heading reference"
    if guidance == "FaultAwareGuidance":
        return "from the heading the fault-aware guidance commands"
    return f"from the heading the guidance commands ({guidance})"


def _loop_warning(scenario) -> str | None:
    """One line when the scenario's sampled loop about hover is unstable or fragile.

    None when it is fine, and when it cannot be linearised about hover (e.g. a vehicle
    whose working thrusters cannot hold hover): the run itself shows what happens then.
    The answer is kept in the user's cache folder (:mod:`auvctl.cli._cache`), so only the
    first run of a scenario pays for python-control.
    """
    from ._cache import cached

    def check() -> dict:
        from ..exceptions import AuvctlError
        from ..linear.tuning import check_scenario_loop, loop_warning

        try:
            return {"warning": loop_warning(check_scenario_loop(scenario), scenario),
                    "checked": True}
        except AuvctlError:
            return {"warning": None, "checked": False}  # not kept: checked again next time

    def valid(answer: object) -> bool:
        return (isinstance(answer, dict) and set(answer) == {"warning", "checked"}
                and answer["checked"] is True
                and (answer["warning"] is None or isinstance(answer["warning"], str)))

    # what the check reads (the warning also names the scenario); the faults by their repr
    # (exact for floats), as their options are read-only mappings, which do not pickle
    key = (scenario.name, scenario.vehicle, scenario.gains, scenario.allocator,
           sorted(dict(scenario.allocator_options).items()), repr(scenario.faults.faults),
           scenario.options.control_rate)
    return cached("loop-check", key, check, valid=valid,
                  keep=lambda answer: answer["checked"])["warning"]
