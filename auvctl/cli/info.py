"""``auvctl info``: a vehicle's parameters, mass matrix, B matrix and thrust bounds."""

from __future__ import annotations

import argparse
from typing import TYPE_CHECKING

from ._common import (
    add_format_arguments,
    add_vehicle_argument,
    output_format,
    print_json,
    print_tables,
    terminal_width,
    vehicle_arg,
)

if TYPE_CHECKING:
    import numpy as np


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "info",
        help="show a vehicle's parameters, mass matrix M, configuration matrix B, thrust bounds",
        description="Show a vehicle's parameter set, the total mass matrix M = M_RB + M_A, "
        "the thruster configuration matrix B (tau = B T) and the thrust bounds implied by the "
        "voltage limit. With --list: the built-in vehicles, scenarios and campaigns, by name.",
    )
    add_vehicle_argument(p, positional=True)
    p.add_argument("--list", action="store_true",
                   help="list the built-in vehicles, scenarios and campaigns instead (as "
                        "'auvctl list')")
    add_format_arguments(p)
    p.set_defaults(func=run)


def vehicle_summary(name_or_path: str) -> dict:
    """Everything ``auvctl info`` shows, as a dict of plain values (SI units)."""
    import numpy as np

    from ..params import load_vehicle
    from ..vehicle import VehicleModel

    v = load_vehicle(name_or_path)
    model = VehicleModel(v)
    # The model's bounds at V_max within the file's thrust_min_N/thrust_max_N.
    t_min, t_max = v.thrust_bounds()
    tp = v.thruster_params
    return {
        "name": v.name,
        "source": v.source,
        "description": v.description,
        "mass_kg": v.mass,
        "inertia_kg_m2": v.inertia,
        "r_G_m": v.r_G,
        "r_B_m": v.r_B,
        "weight_N": v.weight,
        "buoyancy_N": v.buoyancy,
        "gravity_m_s2": v.gravity,
        "added_mass": v.added_mass,
        "linear_damping": v.linear_damping,
        "quadratic_damping": v.quadratic_damping,
        "thrusters": [
            {
                "name": t.name,
                "position_m": t.position,
                "direction": t.direction,
                **{k: float(np.broadcast_to(getattr(tp, k), (v.n_thrusters,))[i])
                   for k in ("Ra", "Km", "Jp", "Tnn", "Qnn", "V_max")},
                "thrust_min_N": t_min[i],
                "thrust_max_N": t_max[i],
            }
            for i, t in enumerate(v.thrusters)
        ],
        "mass_matrix": model.M,
        "configuration_matrix": model.B,
    }


def _snap(values, scale: float) -> np.ndarray:
    """Round-off below 1e-12 of ``scale`` shown as exact zero (no ``-0`` on screen)."""
    import numpy as np

    a = np.asarray(values, dtype=float)
    return np.where(np.abs(a) <= 1e-12 * scale, 0.0, a) + 0.0


def info_tables(s: dict) -> list:
    """The thruster table and the matrices M and B of :func:`vehicle_summary` as Tables."""
    import numpy as np

    from ..tables import Table

    dofs = ["X", "Y", "Z", "K", "M", "N"]
    names = [t["name"] for t in s["thrusters"]]
    thr = Table(
        ["thruster", "x [m]", "y [m]", "z [m]", "dir x", "dir y", "dir z", "T min [N]",
         "T max [N]", "V_max [V]"],
        [[t["name"], *_snap(t["position_m"], 1.0), *_snap(t["direction"], 1.0),
          t["thrust_min_N"], t["thrust_max_N"], t["V_max"]] for t in s["thrusters"]],
        "Thrusters: position in the body frame (x forward, y starboard, z down), thrust "
        "direction, thrust bounds at the voltage limit", name="thrusters")
    M = np.asarray(s["mass_matrix"], dtype=float)
    mass = Table(["", *[f"{d}" for d in ("u", "v", "w", "p", "q", "r")]],
                 [[d, *_snap(row, np.abs(M).max())] for d, row in zip(dofs, M, strict=True)],
                 "Total mass matrix M = M_RB + M_A [kg, kg m, kg m^2]", name="mass_matrix")
    B = np.asarray(s["configuration_matrix"], dtype=float)
    conf = Table(["", *names],
                 [[d, *_snap(row, np.abs(B).max())] for d, row in zip(dofs, B, strict=True)],
                 "Configuration matrix B (tau = B T) [-, m]", name="configuration_matrix")
    return [thr, mass, conf]


def _builtins() -> dict[str, list[dict[str, str]]]:
    from ..campaign import builtin_campaigns, load_campaign
    from ..params import builtin_vehicles, load_vehicle
    from ..scenario import builtin_scenarios, load_scenario

    return {
        "vehicles": [{"name": n, "description": load_vehicle(n).description}
                     for n in builtin_vehicles()],
        "scenarios": [{"name": n, "description": load_scenario(n).description}
                      for n in builtin_scenarios()],
        "campaigns": [{"name": n, "description": load_campaign(n).description}
                      for n in builtin_campaigns()],
    }


def run(args: argparse.Namespace) -> int:
    import textwrap

    fmt = output_format(args)
    width = terminal_width(args)
    if args.list:
        found = _builtins()
        if fmt == "json":
            print_json(found)
            return 0
        for k, (kind, items) in enumerate(found.items()):
            print(("\n" if k else "") + f"built-in {kind}:")
            pad = max(len(i["name"]) for i in items) + 4
            for i in items:
                print(textwrap.fill(i["description"], width,
                                    initial_indent=f"  {i['name']:<{pad - 2}}",
                                    subsequent_indent=" " * pad))
        return 0
    s = vehicle_summary(vehicle_arg(args))
    if fmt == "json":
        print_json(s)
        return 0
    tables = info_tables(s)
    if fmt == "text":
        for line in (f"{s['name']}: {s['description']}", f"source: {s['source']}"):
            print(textwrap.fill(line, width, subsequent_indent="  "))
        print(f"mass {s['mass_kg']:g} kg, weight {s['weight_N']:g} N, buoyancy "
              f"{s['buoyancy_N']:g} N")
        I = _snap(s["inertia_kg_m2"], 1.0)  # noqa: E741 - Fossen's name
        print("inertia about CG [kg m^2]: " + ", ".join(f"{x:g}" for x in I))
        print("r_G [m]: " + ", ".join(f"{x:g}" for x in _snap(s["r_G_m"], 1.0))
              + "   r_B [m]: " + ", ".join(f"{x:g}" for x in _snap(s["r_B_m"], 1.0)))
        print()
    print_tables(tables, fmt, width)
    return 0
