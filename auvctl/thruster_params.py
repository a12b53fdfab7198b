"""The parameters of a DC-motor + propeller thruster (paper Table I), one set per vehicle.

:class:`ThrusterParams` holds them, a float or one value per thruster each, with the optional
direction-dependent and friction terms of an identified thruster
(:mod:`auvctl.identification`); :func:`per_thruster` broadcasts a field to the thrusters.
The equations that use them are in :mod:`auvctl.thruster` (which re-exports both names) and
:mod:`auvctl.rotor`. Units: [ohm], [N m/A], [kg m^2], [N/rps^2], [N m/rps^2], [V], [A].
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .exceptions import ParameterError

__all__ = ["ThrusterParams", "per_thruster"]

#: The optional fields of :class:`ThrusterParams` for a propeller that is not symmetric.
_DIRECTIONAL = ("Tnn_rev", "Qnn_rev", "Tn3", "Tn3_rev", "B_visc")

def per_thruster(x: ArrayLike, m: int) -> NDArray[np.float64]:
    """A scalar or ``(m,)`` parameter as a read-only ``(m,)`` float array (one per thruster).

    Parameters
    ----------
    x : float or (m,) array_like
        A parameter such as a field of :class:`ThrusterParams`.
    m : int
        Number of thrusters.

    Returns
    -------
    (m,) ndarray
        A broadcast view; copy it (``np.array``) before writing.
    """
    a = np.asarray(x, dtype=float)
    if a.shape == (m,):  # already one per thruster: a read-only view, without broadcasting
        view = a.view()
        view.flags.writeable = False
        return view
    return np.broadcast_to(a, (m,))


@dataclass(frozen=True)
class ThrusterParams:
    """Parameters of a DC-motor + propeller thruster (paper Table I).

    Each field is a float, or an ``(m,)`` array holding one value per thruster.

    Attributes
    ----------
    Ra : float or (m,) ndarray
        Armature resistance [ohm].
    Km : float or (m,) ndarray
        Motor constant (torque per current, and back-EMF per rad/s) [N m/A].
    Jp : float or (m,) ndarray
        Moment of inertia of rotor and propeller [kg m^2].
    Tnn : float or (m,) ndarray
        Thrust coefficient in ``T = Tnn |n| n`` [N/rps^2].
    Qnn : float or (m,) ndarray
        Torque coefficient in ``Q = Qnn |n| n`` [N m/rps^2].
    V_max : float or (m,) ndarray
        Supply voltage limit; the input saturates at ``+-V_max`` [V].
    I_max : float or (m,) ndarray or None, default None
        Current limit of the driver [A], positive (``inf`` for a thruster without one): the
        driver lowers ``|V|`` so that ``|i_a| <= I_max``
        (:func:`auvctl.rotor.driver_voltage_coef`). ``None``: no limit (the paper's driver).
        Vehicle files give it as ``I_max`` in ``[thruster_model]`` or per thruster.
    Tnn_rev, Qnn_rev : float or (m,) ndarray or None, default None
        Thrust and torque coefficients in reverse (``n < 0``) [N/rps^2], [N m/rps^2], for a
        propeller that is not symmetric (an identified thruster,
        :mod:`auvctl.identification`); ``None``: ``Tnn`` and ``Qnn``.
    Tn3, Tn3_rev : float or (m,) ndarray or None, default None
        Speed-dependent thrust ``T = Tnn_s n^2 + Tn3_s n^3`` forward and reverse [N/rps^3],
        ``>= 0`` (:func:`auvctl.rotor.directional_law`); ``None``: 0.
    B_visc : float or (m,) ndarray or None, default None
        Viscous friction of the motor [N m s/rad], torque ``2 pi B_visc n``; ``None``: 0
        (the paper's motor). Not combined with ``I_max``.
    """

    Ra: ArrayLike
    Km: ArrayLike
    Jp: ArrayLike
    Tnn: ArrayLike
    Qnn: ArrayLike
    V_max: ArrayLike
    I_max: ArrayLike | None = None
    Tnn_rev: ArrayLike | None = None
    Qnn_rev: ArrayLike | None = None
    Tn3: ArrayLike | None = None
    Tn3_rev: ArrayLike | None = None
    B_visc: ArrayLike | None = None

    def __post_init__(self) -> None:
        for f in fields(self):
            if f.name in _DIRECTIONAL:
                raw = getattr(self, f.name)
                if raw is not None:
                    value = np.asarray(raw, dtype=float)
                    ok = value >= 0 if f.name in ("Tn3", "Tn3_rev", "B_visc") else value > 0
                    if not np.all(np.isfinite(value)) or not np.all(ok):
                        raise ParameterError(
                            f"thruster parameter {f.name}: expected finite values "
                            f"{'>= 0' if f.name in ('Tn3', 'Tn3_rev', 'B_visc') else '> 0'},"
                            f" got {value.tolist()}")
                    object.__setattr__(self, f.name, value if value.ndim else float(value))
                continue
            if f.name == "I_max":
                if self.I_max is not None:
                    value = np.asarray(self.I_max, dtype=float)
                    if np.any(np.isnan(value)) or np.any(value <= 0):
                        raise ParameterError(
                            f"thruster parameter I_max: expected positive values [A] (inf "
                            f"for no limit), got {value.tolist()}")
                    object.__setattr__(self, "I_max", value if value.ndim else float(value))
                continue
            value = np.asarray(getattr(self, f.name), dtype=float)
            if not np.all(np.isfinite(value)) or np.any(value <= 0):
                raise ParameterError(
                    f"thruster parameter {f.name}: expected positive finite values, "
                    f"got {value.tolist()}"
                )
            object.__setattr__(self, f.name, value if value.ndim else float(value))

        if self.directional and self.I_max is not None:
            raise ParameterError(
                "thruster parameters: a current limit I_max is modelled for the paper's "
                "symmetric motor only; expected no I_max with Tnn_rev, Qnn_rev, Tn3, Tn3_rev "
                "or B_visc, got both")

    @property
    def directional(self) -> bool:
        """Whether any direction-dependent or friction parameter is given (then the
        equations of :func:`auvctl.rotor.directional_law` and friction apply)."""
        return any(getattr(self, name) is not None for name in _DIRECTIONAL)

    def reverse_coefficients(self, m: int) -> tuple[NDArray[np.float64], ...]:
        """The direction-dependent coefficients of ``m`` thrusters, defaults filled in.

        Returns
        -------
        Tnn_rev, Qnn_rev, Tn3, Tn3_rev, B_visc : (m,) ndarray
            [N/rps^2], [N m/rps^2], [N/rps^3], [N/rps^3], [N m s/rad] (``Tnn``, ``Qnn``
            and zeros where not given).
        """
        def get(name: str, default: ArrayLike) -> NDArray[np.float64]:
            value = getattr(self, name)
            return np.array(per_thruster(default if value is None else value, m))
        return (get("Tnn_rev", self.Tnn), get("Qnn_rev", self.Qnn), get("Tn3", 0.0),
                get("Tn3_rev", 0.0), get("B_visc", 0.0))

    @property
    def size(self) -> int:
        """Number of thrusters the arrays describe (1 when every field is a scalar)."""
        return int(max(np.size(getattr(self, f.name)) for f in fields(self)
                       if getattr(self, f.name) is not None))

    def take(self, index: ArrayLike) -> ThrusterParams:
        """Return the parameters of the thrusters selected by ``index`` (0-based)."""
        idx = np.asarray(index)
        return ThrusterParams(
            **{
                f.name: None if getattr(self, f.name) is None
                else per_thruster(getattr(self, f.name), self.size)[idx]
                for f in fields(self)
            }
        )

    def current_limit(self, m: int) -> NDArray[np.float64]:
        """The driver's current limit of each of ``m`` thrusters [A], ``inf`` where none.

        Parameters
        ----------
        m : int
            Number of thrusters.

        Returns
        -------
        (m,) ndarray
            A new array (``inf`` for every thruster when :attr:`I_max` is ``None``).
        """
        if self.I_max is None:
            return np.full(m, np.inf)
        return np.array(per_thruster(self.I_max, m))


