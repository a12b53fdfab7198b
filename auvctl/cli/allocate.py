"""``auvctl allocate``: allocate one demanded force with one or every method."""

from __future__ import annotations

import argparse

from ..allocation import ALLOCATOR_NAMES, ALLOCATORS
from ..kinematics import DOF_NAMES
from ._common import print_json, terminal_width


def add_failed_argument(p: argparse.ArgumentParser) -> None:
    """``--failed 1,4`` (numbers or names) shared by the allocation commands."""
    p.add_argument("--failed", default="", metavar="LIST",
                   help="failed thrusters, by number or name, comma-separated (e.g. 1,4 or "
                        "T1,T4); default none")


def parse_failed(vehicle, text: str):
    """ThrusterHealth with the thrusters in ``text`` failed (unknown ones: ParameterError)."""
    from ..health import ThrusterHealth

    items = [t.strip() for t in text.split(",") if t.strip()]
    return ThrusterHealth.from_failed(vehicle, items)


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "allocate",
        help="allocate a demanded force tau = [X Y Z K M N] to the thrusters",
        description="Allocate a demanded generalised force (body frame, N and N m) to the "
        "thrusters with the paper's pseudo-inverse family or the constrained QP, for a health "
        "state; print thrusts [N], voltages [V], the achieved force, the residual and the "
        "status of each method.",
    )
    p.add_argument("--tau", nargs=6, type=float, required=True,
                   metavar=DOF_NAMES,
                   help="demanded force [N] and moment [N m], body frame")
    p.add_argument("--vehicle", default="paper-auv",
                   help="built-in vehicle name or TOML file (default paper-auv)")
    add_failed_argument(p)
    p.add_argument("--method", default="all", choices=[*ALLOCATOR_NAMES, "all"],
                   help="allocation method (default all): " + "; ".join(
                       f"{name}: {entry.description}" for name, entry in ALLOCATORS.items()))
    p.add_argument("--repeat", type=int, default=50, metavar="N",
                   help="time N further calls after the first and report their median "
                        "(default 50; the first call also builds the method's set-up for "
                        "this health state and is reported apart)")
    p.add_argument("--json", action="store_true", help="print the results as JSON")
    p.set_defaults(func=run)


def _fmt(values) -> str:
    # + 0.0 turns a -0.0 into 0.0; values that round to zero print without a sign; a huge
    # value (a demand of 1e164 N) prints in exponent form.
    return " ".join(f"{(0.0 if abs(v) < 5e-4 else v) + 0.0:9.3f}" if abs(v) < 1e6
                    else f"{v:9.3g}" for v in values)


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


def run(args: argparse.Namespace) -> int:
    import textwrap

    from ..allocation import make_allocator
    from ..exceptions import InputError, ParameterError
    from ..params import load_vehicle

    if args.repeat < 0:
        raise InputError(f"--repeat: expected a count >= 0, got {args.repeat}")
    vehicle = load_vehicle(args.vehicle)
    health = parse_failed(vehicle, args.failed)
    methods = ALLOCATOR_NAMES if args.method == "all" else (args.method,)
    results, skipped = [], {}
    for name in methods:
        try:
            alloc = make_allocator(name, vehicle)
        except ParameterError as exc:
            if args.method == "all":  # closed forms on a vehicle that is not the paper's
                skipped[name] = str(exc)
                continue
            raise
        results.append(_timed(alloc, args.tau, health, args.repeat))
    if args.json:
        print_json({
            "vehicle": vehicle.name,
            "health": health.describe(vehicle.thruster_names),
            "thrusters": list(vehicle.thruster_names),
            "results": [{**r.to_dict(), "solve_time_s": t_med, "first_call_s": t_first,
                         "timing_repeats": args.repeat} for r, t_first, t_med in results],
            "skipped": skipped,
        })
        return 0
    names = vehicle.thruster_names
    print(f"vehicle {vehicle.name}, {health.describe(names)}; tau = {list(args.tau)} [N, N m]")
    print("residual = achieved - demand [N, N m]; times: the median of "
          f"{args.repeat} calls after a first one that also builds the set-up")
    for r, t_first, t_med in results:
        timing = (f"{t_med * 1e6:.0f} us per call, first call {t_first * 1e6:.0f} us"
                  if args.repeat else f"first call {t_first * 1e6:.0f} us, with set-up")
        print(f"\n{r.method}: {r.status} ({timing})")
        if r.message:
            print(textwrap.fill(r.message, terminal_width(), initial_indent="  ",
                                subsequent_indent="  "))
        print("  thruster     " + " ".join(f"{n:>9}" for n in names))
        print("  thrust [N]   " + _fmt(r.thrust))
        print("  voltage [V]  " + _fmt(r.voltage))
        print("  DOF          " + " ".join(f"{d:>9}" for d in "XYZKMN"))
        print("  achieved     " + _fmt(r.tau_achieved))
        print("  residual     " + _fmt(r.residual))
    for name, why in skipped.items():
        print(f"\n{name}: skipped -- {why}")
    return 0
