"""Vehicle parameter sets: frozen dataclasses loaded from TOML.

A vehicle file has a top-level ``name``, ``source`` and optional ``description``, and the
tables ``[rigid_body]``, ``[hydrodynamics]``, ``[thruster_model]`` and one ``[[thrusters]]``
entry per thruster (see ``auvctl/data/vehicles/paper-auv.toml``, which documents every key and
its unit). Built-in vehicles are loaded by name, a user's own by path, through the same
strict loader: unknown, missing, mistyped or non-finite values, non-positive mass or inertia,
a mass matrix that is not positive definite, zero-length thruster directions and duplicate
thruster names are each a :class:`~auvctl.exceptions.ParameterError` naming the file and key.

Frames and units: body ``x`` forward, ``y`` starboard, ``z`` down; SI units throughout.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .config import TableReader, builtin_names, read_toml, resolve_file
from .exceptions import InputError, ParameterError
from .identification import (
    ThrusterModel,
    duty_to_pwm,
    load_thruster_model,
    pwm_to_thrust,
)
from .mass import added_mass_matrix, rigid_body_mass_matrix
from .thruster import ThrusterParams, per_thruster

__all__ = [
    "Thruster",
    "Vehicle",
    "load_vehicle",
    "builtin_vehicles",
    "parse_vehicle",
]

_THRUSTER_MODEL_KEYS = ("Ra", "Km", "Jp", "Tnn", "Qnn", "V_max")

#: Smallest value accepted for a strictly positive vehicle parameter (mass, inertia and the
#: thruster model's Ra, Km, Jp, Tnn, Qnn, V_max), SI units. The smallest shipped value is
#: 5e-5 (the BlueROV2's Jp); below 1e-9 a value is a mistyped exponent, and its inverse
#: (1/Jp, 1/Ra in the rotor dynamics) would reach 1e9 and beyond.
MIN_POSITIVE = 1e-9
#: Largest ratio of the mass matrix's eigenvalues accepted: beyond 1e12 its inverse, used at
#: every step of a simulation, keeps fewer than 4 significant digits in double precision.
MAX_CONDITION = 1e12
#: Smallest steady-state thrust at ``V_max`` accepted for a thruster [N].
MIN_THRUST = 1e-6


@dataclass(frozen=True)
class Thruster:
    """One thruster: where it is and which way it pushes.

    Attributes
    ----------
    name : str
        User-facing name, e.g. ``"T1"``.
    position : (3,) ndarray
        Position of the thruster relative to the body origin CO, body frame [m].
    direction : (3,) ndarray
        Unit vector of positive thrust, body frame [-] (normalised on load).
    thrust_min, thrust_max : float
        Bounds on the thrust the thruster may deliver [N], ``thrust_min <= 0 <= thrust_max``
        (``thrust_min_N``/``thrust_max_N`` in the file): a limit of the drive or the
        propeller below what the thruster model gives at ``V_max``, e.g. a reverse thrust
        smaller than the forward one. ``-inf``/``inf`` (the default): the thruster model's
        steady-state bounds alone.
    """

    name: str
    position: NDArray[np.float64]
    direction: NDArray[np.float64]
    thrust_min: float = -np.inf
    thrust_max: float = np.inf


@dataclass(frozen=True)
class Vehicle:
    """Parameters of a vehicle: rigid body, hydrodynamics and thrusters (paper Eqs. 3-17).

    Attributes
    ----------
    name : str
        Short name, e.g. ``"paper-auv"``.
    source : str
        Where the numbers come from.
    mass : float
        Rigid-body mass ``m`` [kg].
    inertia : (3,) ndarray
        Principal moments of inertia ``Ix, Iy, Iz`` about the centre of gravity, body
        axes [kg m^2] (Fossen's convention; the paper does not say).
    r_G : (3,) ndarray
        Centre of gravity relative to CO, body frame [m].
    r_B : (3,) ndarray
        Centre of buoyancy relative to CO, body frame [m].
    buoyancy : float
        Buoyancy force ``B`` [N]; equal to the weight ``m g`` for a neutral vehicle.
    gravity : float
        Gravitational acceleration ``g`` [m/s^2].
    added_mass : (6,) ndarray
        Added-mass derivatives ``X_udot, Y_vdot, Z_wdot, K_pdot, M_qdot, N_rdot``
        [kg, kg, kg, kg m^2, kg m^2, kg m^2]; usually <= 0 (Fossen's sign convention).
    linear_damping : (6,) ndarray
        ``Xu, Yv, Zw, Kp, Mq, Nr`` [N s/m, N m s/rad]; <= 0.
    quadratic_damping : (6,) ndarray
        ``Xuu, Yvv, Zww, Kpp, Mqq, Nrr`` [N s^2/m^2, N m s^2/rad^2]; <= 0.
    thrusters : tuple of Thruster
        Thruster geometry, in the order of the allocation vector.
    thruster_params : ThrusterParams
        DC-motor + propeller parameters, one value per thruster (``(m,)`` arrays).
    description : str
        Free text.
    thruster_model : ThrusterModel or None
        The identified thruster (ESC, motor, propeller; :mod:`auvctl.identification`) whose
        physics ``thruster_params`` carries, for a vehicle file with
        ``[thruster_model] file = ...``; ``None`` for the paper's voltage-driven thrusters.
        With it the commands are PWM [us] (:meth:`pwm_commands`).
    supply_V : float or None
        Supply voltage of the ESCs [V] (with ``thruster_model``).
    """

    name: str
    source: str
    mass: float
    inertia: NDArray[np.float64]
    r_G: NDArray[np.float64]
    r_B: NDArray[np.float64]
    buoyancy: float
    gravity: float
    added_mass: NDArray[np.float64]
    linear_damping: NDArray[np.float64]
    quadratic_damping: NDArray[np.float64]
    thrusters: tuple[Thruster, ...]
    thruster_params: ThrusterParams
    description: str = field(default="")
    thruster_model: ThrusterModel | None = None
    supply_V: float | None = None

    @property
    def has_esc(self) -> bool:
        """Whether the thrusters are ESC-driven identified ones, commanded in PWM."""
        return self.thruster_model is not None

    def pwm_commands(self, voltage: ArrayLike) -> NDArray[np.float64]:
        """PWM commands [us] that make the ESCs apply the motor voltages ``voltage`` [V].

        The duty cycle ``voltage / supply_V`` through the inverse of the ESC's duty curve
        (:func:`auvctl.identification.duty_to_pwm`): 0 V is the neutral command (1500 us
        for the T200), any other voltage a command outside the dead band on its side.

        Parameters
        ----------
        voltage : array_like
            Signed motor voltages [V], any shape.

        Returns
        -------
        ndarray
            Commands [us], the shape of ``voltage``.

        Raises
        ------
        InputError
            If the vehicle's thrusters have no ESC model.
        """
        if self.thruster_model is None:
            raise InputError(
                f"vehicle {self.name!r}: PWM commands need an identified thruster with an ESC "
                "model ([thruster_model] file = ...); its thrusters are voltage-driven")
        return duty_to_pwm(self.thruster_model.esc,
                           np.asarray(voltage, dtype=float) / self.supply_V)

    def pwm_to_thrust(self, pwm_us: ArrayLike) -> NDArray[np.float64]:
        """Steady thrust [N] of this vehicle's ESC-driven thrusters for PWM commands [us]
        at its supply voltage (:func:`auvctl.identification.pwm_to_thrust`).

        Raises
        ------
        InputError
            If the thrusters have no ESC model, or a command lies outside the ESC's range
            (1100 to 1900 us for the T200): the identified curve ends there.
        """
        if self.thruster_model is None:
            self.pwm_commands(0.0)  # raises the no-ESC error
        model = self.thruster_model
        u = np.asarray(pwm_us, dtype=float)
        lo, hi = model.pwm_min_us, model.pwm_max_us
        bad = ~np.isfinite(u) | (u < lo) | (u > hi)
        if np.any(bad):
            raise InputError(f"vehicle {self.name!r}: PWM command: expected {lo:g} to {hi:g} "
                             f"us (the ESC's range), got {float(u[bad].flat[0]):g} us")
        return pwm_to_thrust(model, u, self.supply_V)

    @property
    def weight(self) -> float:
        """Weight ``W = m g`` [N]."""
        return self.mass * self.gravity

    @property
    def n_thrusters(self) -> int:
        """Number of thrusters ``m``."""
        return len(self.thrusters)

    @property
    def thruster_names(self) -> tuple[str, ...]:
        """Thruster names in allocation order."""
        return tuple(t.name for t in self.thrusters)

    @cached_property
    def V_max(self) -> NDArray[np.float64]:
        """Supply voltage limit of each thruster's drive, ``(m,)`` read-only [V].

        The thruster model's ``V_max`` (``[thruster_model]`` or a thruster's own entry in
        the file), one value per thruster: the one place it is read, so health states,
        allocation, rate limits, detectors and results all take it from here.
        """
        V = np.array(per_thruster(self.thruster_params.V_max, self.n_thrusters))
        V.setflags(write=False)
        return V

    def thrust_bounds(self, V_limit: ArrayLike | None = None
                      ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Bounds on each thruster's delivered thrust, ``(lower, upper)`` [N], (m,) each.

        The thruster model's steady-state bounds at the voltage limit
        (:func:`auvctl.thruster.thrust_bounds`, paper Eq. 13 with dn/dt = 0), narrowed by the
        thruster's ``thrust_min``/``thrust_max``: ``max(-T(V), thrust_min)`` and
        ``min(T(V), thrust_max)``. Without those caps the bounds are symmetric.

        Parameters
        ----------
        V_limit : float or (m,) array_like, optional
            Voltage limit of each drive [V]; ``V_max`` if omitted.
        """
        from .thruster import thrust_bounds

        lo, hi = thrust_bounds(self.thruster_params, V_limit)
        cap_lo = np.array([t.thrust_min for t in self.thrusters])
        cap_hi = np.array([t.thrust_max for t in self.thrusters])
        return np.maximum(lo, cap_lo), np.minimum(hi, cap_hi)

    def thruster_index(self, name_or_number: str | int) -> int:
        """0-based index of a thruster given its name (``"T4"``) or 1-based number (``4``).

        Raises
        ------
        ParameterError
            If no thruster has that name or number.
        """
        names = self.thruster_names
        if isinstance(name_or_number, str) and name_or_number in names:
            return names.index(name_or_number)
        try:
            number = int(name_or_number)
        except (TypeError, ValueError):
            number = 0
        if 1 <= number <= len(names) and not isinstance(name_or_number, bool):
            return number - 1
        raise ParameterError(
            f"vehicle {self.name!r} has no thruster {name_or_number!r}; it has "
            f"{', '.join(names)} (numbers 1..{len(names)})"
        )


def builtin_vehicles() -> list[str]:
    """Names of the vehicle files shipped with auvctl (``auvctl/data/vehicles``)."""
    return builtin_names("vehicles")


def load_vehicle(name_or_path: str | Path = "paper-auv") -> Vehicle:
    """Load a built-in vehicle by name, or a vehicle TOML file by path.

    Parameters
    ----------
    name_or_path : str or pathlib.Path, default "paper-auv"
        A name from :func:`builtin_vehicles` or the path of a TOML file.

    Returns
    -------
    Vehicle

    Raises
    ------
    ParameterError
        If the file is missing, not TOML, or any value is invalid; the message names the
        file and the key.

    Examples
    --------
    >>> from auvctl import load_vehicle
    >>> load_vehicle("paper-auv").mass
    390.0
    """
    path = resolve_file("vehicles", name_or_path)
    return parse_vehicle(read_toml(path), source_name=path.name)


#: Coulomb friction below this fraction of the stall torque at the supply voltage is left
#: out of the closed-loop plant (whose rotor solution has no stiction region).
_COULOMB_NEGLIGIBLE = 1e-9


def _identified_thrusters(tm: TableReader, source_name: str
                          ) -> tuple[ThrusterModel, float, dict]:
    """``[thruster_model]`` naming an identified thruster file: the model, the supply voltage
    and the :class:`ThrusterParams` fields it gives (``"defaults"``: the shared ones)."""
    file = tm.string("file")
    try:
        model = load_thruster_model(file)
    except ParameterError as exc:  # name the vehicle file too: the thruster file is a value
        raise ParameterError(f"{source_name}: thruster_model.file: {exc}") from None
    fitted = model.fitted_supply_V
    supply_V = tm.number("supply_V", positive=True, minimum=MIN_POSITIVE)
    # Outside the fitted supply range the model extrapolates (its leave-one-voltage-out
    # errors at the outer voltages are already the largest): refused, not warned, so a
    # number that looks measured never comes from an extrapolation.
    if fitted and not min(fitted) <= supply_V <= max(fitted):
        raise tm.error("supply_V", f"a supply voltage within the range the thruster model "
                       f"{model.name!r} was fitted to, {min(fitted):g} to {max(fitted):g} V",
                       supply_V)
    Jp = tm.number("Jp", positive=True, minimum=MIN_POSITIVE)
    esc, motor, prop = model.esc, model.motor, model.propeller
    if esc.duty_gain_fwd != esc.duty_gain_rev:
        raise tm.error("file", "a thruster whose ESC reaches the same duty at full forward "
                       "and full reverse command (the plant's voltage limit is symmetric)",
                       f"duty gains {esc.duty_gain_fwd:g} and {esc.duty_gain_rev:g}")
    Ra, Km = motor.resistance_ohm, motor.torque_constant_Nm_per_A
    stall = Km * esc.duty_gain_fwd * supply_V / Ra
    if motor.coulomb_friction_Nm > _COULOMB_NEGLIGIBLE * stall:
        raise tm.error("file", f"a thruster model whose Coulomb friction is negligible "
                       f"(below {_COULOMB_NEGLIGIBLE:g} of the stall torque {stall:.3g} N m; "
                       "the closed-loop rotor has no stiction region)",
                       f"{motor.coulomb_friction_Nm:.3g} N m")
    defaults = {"Ra": Ra, "Km": Km, "Jp": Jp, "Tnn": prop.thrust_fwd_N_per_rps2,
                "Qnn": prop.torque_fwd_Nm_per_rps2, "V_max": esc.duty_gain_fwd * supply_V}
    return model, supply_V, {
        "defaults": defaults,
        "Tnn_rev": prop.thrust_rev_N_per_rps2, "Qnn_rev": prop.torque_rev_Nm_per_rps2,
        "Tn3": prop.thrust_speed_fwd_N_per_rps3, "Tn3_rev": prop.thrust_speed_rev_N_per_rps3,
        "B_visc": motor.viscous_friction_Nm_s_per_rad}


def parse_vehicle(data: dict, source_name: str = "<vehicle>") -> Vehicle:
    """Build a :class:`Vehicle` from an already-parsed TOML document.

    Parameters
    ----------
    data : dict
        The document, as :func:`tomllib.load` returns it.
    source_name : str
        Name used in error messages (usually the file name).

    Returns
    -------
    Vehicle
    """
    top = TableReader(data, source_name)
    name = top.string("name")
    source = top.string("source")
    description = top.string("description", "")

    rb = top.table("rigid_body")
    mass = rb.number("mass", positive=True, minimum=MIN_POSITIVE)
    inertia = rb.vector("inertia", 3, positive=True)
    if np.any(inertia < MIN_POSITIVE):
        raise rb.error("inertia", f"moments >= {MIN_POSITIVE:g} kg m^2", inertia.tolist())
    r_G = rb.vector("r_G", 3)
    r_B = rb.vector("r_B", 3)
    gravity = rb.number("gravity", 9.81, positive=True)
    buoyancy = rb.number("buoyancy", mass * gravity, nonnegative=True)
    rb.finish()

    hy = top.table("hydrodynamics")
    # Any sign: identified added-mass derivatives are occasionally positive; what must hold is
    # that the total mass matrix is positive definite, checked below.
    added_mass = hy.vector("added_mass", 6)
    linear_damping = hy.vector("linear_damping", 6, nonpositive=True)
    quadratic_damping = hy.vector("quadratic_damping", 6, nonpositive=True)
    hy.finish()

    tm = top.table("thruster_model")
    identified = None
    if tm.has("file"):  # an identified thruster (auvctl/data/thrusters) at a supply voltage
        identified, supply_V, directional = _identified_thrusters(tm, source_name)
        defaults = directional.pop("defaults")
        I_max_default = None
    else:
        supply_V, directional = None, {}
        defaults = {k: tm.number(k, positive=True, minimum=MIN_POSITIVE)
                    for k in _THRUSTER_MODEL_KEYS}
        # The driver's current limit [A] (ThrusterParams.I_max): optional, none by default.
        I_max_default = tm.number("I_max", None, positive=True, minimum=MIN_POSITIVE)
    tm.finish()

    entries = top.tables("thrusters")
    if not entries:
        raise ParameterError(f"{source_name}: thrusters: expected at least one [[thrusters]]")
    thrusters = []
    per_thruster = {k: [] for k in _THRUSTER_MODEL_KEYS}
    I_max = []
    for entry in entries:
        t_name = entry.string("name")
        position = entry.vector("position", 3)
        direction = entry.vector("direction", 3)
        # Normalised through its largest component, so that no square over- or underflows.
        peak = float(np.max(np.abs(direction)))
        unit = direction / peak if peak > 0 else direction
        length = float(np.linalg.norm(unit)) * peak
        if length < 1e-9:
            raise entry.error("direction", "a non-zero vector", direction.tolist())
        for k in _THRUSTER_MODEL_KEYS:  # optional per-thruster override of [thruster_model]
            per_thruster[k].append(defaults[k] if identified else entry.number(
                k, defaults[k], positive=True, minimum=MIN_POSITIVE))
        I_max.append(None if identified else entry.number(
            "I_max", I_max_default, positive=True, minimum=MIN_POSITIVE))
        # Optional thrust caps [N] (asymmetric bounds: forward larger than reverse).
        t_min = entry.number("thrust_min_N", -np.inf, maximum=0.0)
        t_max = entry.number("thrust_max_N", np.inf, minimum=0.0)
        entry.finish()
        if t_name in (t.name for t in thrusters):
            raise entry.error("name", "a name no other thruster has", t_name)
        thrusters.append(Thruster(t_name, position, unit / np.linalg.norm(unit),
                                  float(t_min), float(t_max)))
    top.finish()

    vehicle = Vehicle(
        name=name,
        source=source,
        description=description,
        mass=mass,
        inertia=inertia,
        r_G=r_G,
        r_B=r_B,
        buoyancy=buoyancy,
        gravity=gravity,
        added_mass=added_mass,
        linear_damping=linear_damping,
        quadratic_damping=quadratic_damping,
        thrusters=tuple(thrusters),
        thruster_params=ThrusterParams(
            **{k: np.array(v) for k, v in per_thruster.items()},
            I_max=None if all(i is None for i in I_max)
            else np.array([np.inf if i is None else i for i in I_max]),
            **{k: np.full(len(thrusters), v) for k, v in directional.items()}),
        thruster_model=identified,
        supply_V=supply_V,
    )
    M = rigid_body_mass_matrix(mass, inertia, r_G) + added_mass_matrix(added_mass)
    eig = np.linalg.eigvalsh(M)
    if eig.min() <= 0:
        raise ParameterError(
            f"{source_name}: the total mass matrix M = M_RB + M_A is not positive definite "
            f"(smallest eigenvalue {eig.min():.6g}); check rigid_body.inertia, rigid_body.r_G "
            "and hydrodynamics.added_mass"
        )
    if eig.max() > MAX_CONDITION * eig.min():
        raise ParameterError(
            f"{source_name}: the total mass matrix M = M_RB + M_A is too ill-conditioned to "
            f"invert reliably (eigenvalues {eig.min():.3g} .. {eig.max():.3g}, ratio above "
            f"{MAX_CONDITION:g}); check rigid_body.mass, rigid_body.inertia and "
            "hydrodynamics.added_mass"
        )
    # The thrust each thruster makes at its voltage limit scales every allocation; it must
    # be a usable positive number (a tiny V_max or Tnn would make it 0 or subnormal).
    from .thruster import thrust_bounds

    T_max = thrust_bounds(vehicle.thruster_params)[1]
    bad = np.flatnonzero(~(np.isfinite(T_max) & (T_max >= MIN_THRUST)))
    lo, hi = vehicle.thrust_bounds()
    capped = np.flatnonzero(np.maximum(hi, -lo) < MIN_THRUST)
    if capped.size and not bad.size:
        i = int(capped[0])
        raise ParameterError(
            f"{source_name}: thrusters[{i}] ({thrusters[i].name}): thrust_min_N and "
            f"thrust_max_N leave it [{lo[i]:.3g}, {hi[i]:.3g}] N; expected at least "
            f"{MIN_THRUST:g} N in one direction")
    if bad.size:
        i = int(bad[0])
        raise ParameterError(
            f"{source_name}: thrusters[{i}] ({thrusters[i].name}): the steady-state thrust at "
            f"V_max is {T_max[i]:.3g} N; expected at least {MIN_THRUST:g} N (check V_max, "
            "Tnn, Km, Ra and Qnn)"
        )
    return vehicle
