"""``auvctl allocate``: allocate one demanded force with one or every method."""

from __future__ import annotations

import argparse

from ._common import (
    add_failed_argument,
    add_format_arguments,
    add_method_argument,
    add_problem_argument,
    add_vehicle_argument,
    failed_text,
    method_names,
    output_format,
    print_json,
    print_tables,
    terminal_width,
    vehicle_arg,
)


def parse_failed(vehicle, text: str | None):
    """ThrusterHealth with the thrusters in ``text`` failed (unknown ones: ParameterError).

    ``vehicle`` is a :class:`~auvctl.params.Vehicle` or a raw
    :class:`~auvctl.allocation.AllocationProblem` (actuators by name or 1-based number).
    """
    import numpy as np

    from ..allocation import AllocationProblem
    from ..exceptions import ParameterError
    from ..health import ThrusterHealth

    items = [t.strip() for t in (text or "").split(",") if t.strip()]
    if not isinstance(vehicle, AllocationProblem):
        return ThrusterHealth.from_failed(vehicle, text or "")
    names = vehicle.names
    m = len(names)
    failed = []
    for item in items:
        if item in names:
            failed.append(names.index(item))
        elif item.isdigit() and 1 <= int(item) <= m:
            failed.append(int(item) - 1)
        else:
            raise ParameterError(f"--failed: problem {vehicle.name!r} has no actuator {item!r}; "
                                 f"it has {', '.join(names)} (numbers 1..{m})")
    return ThrusterHealth(np.ones(m), np.ones(m)).with_failed(failed)


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "allocate",
        help="allocate a demanded force tau = [X Y Z K M N] to the thrusters",
        description="Allocate a demanded generalised force (body frame, N and N m) to the "
        "thrusters with one allocation method or all of them, for a health state. Prints "
        "one table with a row per method: status, thrusts [N], time per call, and the "
        "residual (achieved - demand); --verbose adds each method's message, voltages and "
        "achieved force. With --problem, allocate a raw problem instead (a built-in one or a "
        "TOML file with B, lower, upper and optional names, dof_names, weights, unit): --tau "
        "then has one value per row of B and no voltage is printed.",
    )
    p.add_argument("--tau", nargs="+", type=float, required=True, metavar="F",
                   help="demanded X Y Z [N] and K M N [N m], body frame (with --problem: one "
                        "value per row of B)")
    add_vehicle_argument(p)
    add_problem_argument(p)
    add_failed_argument(p)
    add_method_argument(p, "all", extra=("all",))
    p.add_argument("--units", choices=("thrust", "pwm"), default="thrust",
                   help="pwm: also print the command each ESC gets [us] (a vehicle with "
                        "identified ESC-driven thrusters, e.g. bluerov2-heavy-t200): the "
                        "steady-state voltage's duty cycle through the ESC's inverse map, "
                        "1500 us for zero thrust")
    p.add_argument("--repeat", type=int, default=50, metavar="N",
                   help="time N further calls after the first and report their median "
                        "(default 50; the first call also builds the method's set-up for "
                        "this health state and is reported apart)")
    p.add_argument("--verbose", "-v", action="store_true",
                   help="also each method's message, voltages and achieved force")
    add_format_arguments(p)
    p.set_defaults(func=run)


def _timed(alloc, tau, health, repeat: int):
    """The result of a first call, its time, and the median time of ``repeat`` more [s].

    The first call builds what the method keeps per health state (factorisations, the QP);
    the next calls reuse it, as every step of a simulation does.
    """
    import statistics
    import time

    alloc.reset()
    t0 = time.perf_counter()
    result = alloc.allocate(tau, health)
    first = time.perf_counter() - t0
    times = []
    for _ in range(repeat):
        alloc.reset()  # a method with memory (rate limits) times the same first step
        t0 = time.perf_counter()
        alloc.allocate(tau, health)
        times.append(time.perf_counter() - t0)
    return result, first, (statistics.median(times) if times else float("nan"))


def allocation_tables(results, names, repeat: int, skipped: dict[str, str],
                      verbose: bool, rows: tuple[str, ...] | None = None,
                      units: tuple[str, ...] = ("N", "N", "N", "N m", "N m", "N m"),
                      actuator_unit: str = "N", voltages: bool = True,
                      pwm=None) -> list:
    """The tables of ``auvctl allocate``: per method thrusts and residual (and with
    ``verbose`` voltages and achieved force). ``rows``, ``units`` and ``actuator_unit``
    name a raw problem's rows and units (``rows`` by default the vehicle's DOFs, X Y Z K M
    N); it has no voltages. ``pwm``: a function from a method's voltages [V] to its PWM
    commands [us] (a table of them follows the thrusts)."""
    import numpy as np

    from ..allocation.setup import MET_TOL
    from ..kinematics import DOF_NAMES
    from ..tables import Table

    rows = DOF_NAMES if rows is None else rows

    def clean(values, tol: float = 1e-9):
        # Below the tolerance of a met demand (MET_TOL relative to the demand, the same
        # test as the status) a value is solver round-off and prints as 0 (no "-0").
        a = np.asarray(values, dtype=float)
        return (np.where(np.abs(a) <= tol, 0.0, a) + 0.0).tolist()

    if results:
        tau = np.asarray(results[0][0].tau, dtype=float)
        met = MET_TOL * (1.0 + float(np.abs(tau).max()))
    else:
        met = 0.0

    timing = (f"time per call: the median of {repeat} calls after a first one, which also "
              "builds the method's set-up for this health state" if repeat else
              "time: the first call, with the set-up")
    au = actuator_unit
    thrust = Table(
        ["method", "status", *[f"{n} [{au}]" for n in names], "time [us]"],
        [[r.method, r.status, *clean(r.thrust),
          1e6 * (t_med if repeat else t_first)] for r, t_first, t_med in results],
        f"Thrust per method [{au}]" if au == "N" else f"Actuator value per method [{au}]",
        name="allocation_thrust",
        notes=(timing, *[f"{k} skipped: {why}" for k, why in skipped.items()]))
    residual = Table(
        ["method", *[f"{d} [{u}]" for d, u in zip(rows, units, strict=True)]],
        [[r.method, *clean(r.residual, met)] for r, _, _ in results],
        "Residual = achieved - demand, per method", name="allocation_residual",
        notes=(f"0: below {met:.2g} {'N (N m)' if au == 'N' else au}, the tolerance within "
               "which a demand counts as met.",) if met else ())
    tables = [thrust, residual]
    if pwm is not None:
        tables.insert(1, Table(
            ["method", *[f"{n} [us]" for n in names]],
            [[r.method, *np.round(pwm(r.voltage), 3).tolist()] for r, _, _ in results],
            "PWM command per method [us]", name="allocation_pwm",
            notes=("the steady-state command for each thrust through the ESC's inverse map; "
                   "1500 us (neutral) for zero thrust, a command outside the dead band for "
                   "any other",)))
    if verbose and voltages:
        tables.append(Table(
            ["method", *[f"{n} [V]" for n in names]],
            [[r.method, *clean(r.voltage)] for r, _, _ in results],
            "Steady-state voltage per method [V]", name="allocation_voltage"))
    if verbose:
        tables.append(Table(
            ["method", *[f"{d} [{u}]" for d, u in zip(rows, units, strict=True)]],
            [[r.method, *clean(r.tau_achieved)] for r, _, _ in results],
            "Achieved B T per method", name="allocation_achieved"))
    return tables


def run(args: argparse.Namespace) -> int:
    import textwrap

    from ..allocation import ALLOCATOR_NAMES, make_allocator
    from ..exceptions import InputError, ParameterError
    from ..kinematics import DOF_NAMES
    from ..params import load_vehicle

    fmt = output_format(args)
    if args.repeat < 0:
        raise InputError(f"--repeat: expected a count >= 0, got {args.repeat}")
    asked = method_names(args)
    every = "all" in asked
    if every and len(asked) > 1:
        raise InputError("--method all already means every method; give 'all' alone")
    if args.problem is not None:
        if args.vehicle is not None:
            raise InputError("give --vehicle or --problem, not both")
        from ..allocation import load_problem

        target = load_problem(args.problem)
        if len(args.tau) != target.n_rows:
            raise InputError(f"--tau: expected {target.n_rows} values (one per row of B: "
                             f"{', '.join(target.dof_names)}), got {len(args.tau)}")
        names, rows = target.names, tuple(target.dof_names)
        units, au, who = (target.unit,) * len(rows), target.unit, target.describe()
    else:
        if len(args.tau) != 6:
            raise InputError(f"--tau: expected 6 values {' '.join(DOF_NAMES)} [N, N m], got "
                             f"{len(args.tau)}")
        target = vehicle = load_vehicle(vehicle_arg(args))
        names, rows = vehicle.thruster_names, DOF_NAMES
        units, au, who = ("N", "N", "N", "N m", "N m", "N m"), "N", f"vehicle {vehicle.name}"
    pwm = None
    if args.units == "pwm":
        if args.problem is not None or not target.has_esc:
            what = (f"problem {target.name!r} is a raw allocation problem" if args.problem
                    is not None else f"vehicle {target.name!r} has voltage-driven thrusters")
            raise InputError(f"--units pwm: expected a vehicle with identified ESC-driven "
                             f"thrusters (e.g. bluerov2-heavy-t200); {what}, no ESC model")
        pwm = target.pwm_commands
    health = parse_failed(target, failed_text(args))
    methods = ALLOCATOR_NAMES if every else tuple(asked)
    results, skipped = [], {}
    for name in methods:
        try:
            alloc = make_allocator(name, target)
        except (ParameterError, InputError) as exc:
            if every:  # closed forms off the paper's layout, rate limits on a raw problem
                skipped[name] = str(exc)
                continue
            raise
        results.append(_timed(alloc, args.tau, health, args.repeat))
    tables = allocation_tables(results, names, args.repeat, skipped, args.verbose, rows,
                               units, au, voltages=args.problem is None, pwm=pwm)
    if fmt == "json":
        source = ({"vehicle": target.name, "thrusters": list(names)} if args.problem is None
                  else {"problem": target.name, "actuators": list(names), "rows": list(rows),
                        "unit": target.unit, "lower": target.lower.tolist(),
                        "upper": target.upper.tolist()})
        print_json({
            **source,
            "health": health.describe(names),
            "results": [{**r.to_dict(), "solve_time_s": t_med, "first_call_s": t_first,
                         "timing_repeats": args.repeat,
                         **({"pwm_us": pwm(r.voltage).tolist()} if pwm is not None else {})}
                        for r, t_first, t_med in results],
            "skipped": skipped,
        })
        return 0
    width = terminal_width(args)
    if fmt == "text":
        tau = ", ".join(f"{x:g}" for x in args.tau)
        print(textwrap.fill(f"{who}, {health.describe(names)}; tau = [{tau}]"
                            + (" [N, N m]" if args.problem is None else ""), width,
                            subsequent_indent="  "))
        print()
    print_tables(tables, fmt, width)
    if fmt == "text":
        shown = [(r.method, r.message) for r, _, _ in results if r.message]
        if shown and (args.verbose or len(results) == 1):
            print()
            groups: dict[str, list[str]] = {}
            for method, message in shown:  # methods with the same words share a line
                groups.setdefault(message, []).append(method)
            for message, who in groups.items():
                print(textwrap.fill(f"{', '.join(who)}: {message}", width,
                                    subsequent_indent="  "))
        elif shown:
            print(f"\n{len(shown)} methods did not meet the demand exactly; --verbose "
                  "shows what each says")
    return 0
