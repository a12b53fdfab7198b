"""Identification of a thruster's steady-state model from bench data.

- :mod:`~auvctl.identification.bench`: reading bench CSV files (one supply voltage each);
- :mod:`~auvctl.identification.model`: the ESC + DC motor + propeller steady-state model,
  its bench curve at any supply voltage, and its inverse (thrust to command) for allocation;
- :mod:`~auvctl.identification.thruster_file`: thruster model files (TOML), built-in ones by
  name (``t200``);
- :mod:`~auvctl.identification.fit`: the least-squares fit and its leave-one-voltage-out
  validation.

Typical use (docs/identification.rst)::

    from auvctl.identification import (builtin_bench_files, read_bench_files,
                                       fit_thruster_model, leave_one_voltage_out)
    data = read_bench_files(builtin_bench_files("t200"))
    fit = fit_thruster_model(data)
    fit.model                       # a ThrusterModel
    thrust_to_pwm(fit.model, 10.0, supply_V=14.0)
"""

from .bench import (
    KGF,
    RPM_FLOOR,
    BenchData,
    builtin_bench_files,
    read_bench_csv,
    read_bench_files,
)
from .fit import (
    ABLATION,
    FULL_TERMS,
    PLAIN_TERMS,
    FitResult,
    ModelTerms,
    ResidualScales,
    ResidualStats,
    Validation,
    fit_thruster_model,
    leave_one_voltage_out,
    parameter_names,
    residual_stats,
)
from .model import (
    BENCH_PWM_US,
    EscParams,
    MotorParams,
    PropellerParams,
    SteadyState,
    ThrusterModel,
    bench_curve,
    duty_cycle,
    duty_to_pwm,
    esc_supply_current,
    pwm_to_thrust,
    steady_state,
    thrust_limits,
    thrust_to_pwm,
)
from .thruster_file import (
    builtin_thrusters,
    load_thruster_model,
    parse_thruster_model,
    thruster_model_toml,
    write_thruster_model,
)

__all__ = [
    "ABLATION", "BENCH_PWM_US", "FULL_TERMS", "KGF", "PLAIN_TERMS", "RPM_FLOOR",
    "BenchData", "EscParams", "FitResult", "ModelTerms", "MotorParams", "PropellerParams",
    "ResidualScales", "ResidualStats", "SteadyState", "ThrusterModel", "Validation",
    "bench_curve", "builtin_bench_files", "builtin_thrusters", "duty_cycle", "duty_to_pwm",
    "fit_thruster_model", "leave_one_voltage_out", "load_thruster_model", "parameter_names",
    "parse_thruster_model", "pwm_to_thrust", "read_bench_csv", "read_bench_files",
    "residual_stats", "steady_state", "esc_supply_current", "thrust_limits", "thrust_to_pwm",
    "thruster_model_toml", "write_thruster_model",
]
