"""The allocation problem every method solves: a matrix, actuator bounds, names, weights.

An :class:`AllocationProblem` is ``B`` (``n x m``, ``1 <= n <= 6`` controlled rows, any number
``m`` of actuators) with per-actuator bounds ``lower <= u <= upper``, so that the achieved
generalised force is ``B u`` and the allocators look for ``u`` within the bounds with
``B u`` as close to a demand ``v`` as their method makes it. The bounds need not be
symmetric (a thruster pushing harder forward than in reverse, a canard deflecting -55 deg to
+25 deg), but every interval contains 0: a failed actuator delivers nothing, and several
methods start from zero.

A problem is built

- from a vehicle (:meth:`AllocationProblem.from_vehicle`): ``B`` is the configuration
  matrix (paper Eq. 14), the rows are ``X, Y, Z, K, M, N`` and the bounds are each
  thruster's steady-state thrust at its voltage limit (paper Eq. 13 with dn/dt = 0),
  narrowed by the ``thrust_min_N``/``thrust_max_N`` a vehicle file may give per thruster.
  Such a problem keeps its vehicle, so that a health state's voltage limit changes the
  bounds through the thruster model and results report the voltages that deliver the
  thrusts;
- or directly (``AllocationProblem(B, lower, upper, ...)``, or :func:`load_problem` from a
  TOML file): a *raw* problem, e.g. a quadrotor's ``[roll, pitch, yaw, thrust]`` or an
  aircraft's three moments. It has no thruster model: results report the actuator values
  only, and a health state acts through its effectiveness (which scales both bounds) and
  its failures.

Every method of :mod:`auvctl.allocation` accepts either (``make_allocator(name, vehicle)``
or ``make_allocator(name, problem)``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ..exceptions import InputError, ParameterError
from ..kinematics import DOF_NAMES

if TYPE_CHECKING:
    from ..params import Vehicle

__all__ = ["AllocationProblem", "load_problem", "parse_problem", "builtin_problems", "MAX_ROWS"]

#: Most rows a problem may control: the six DOFs of a rigid body.
MAX_ROWS = 6


def _readonly(a: NDArray[np.float64]) -> NDArray[np.float64]:
    a = np.array(a, dtype=float)
    a.setflags(write=False)
    return a


def _float_array(value: ArrayLike, what: str) -> NDArray[np.float64]:
    try:
        return np.array(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(f"AllocationProblem: {what}: expected numbers, got {value!r}") from exc


def _names(value: Any, count: int, default: tuple[str, ...], what: str) -> tuple[str, ...]:
    if value is None:
        return default
    if isinstance(value, str) or not all(isinstance(v, str) and v for v in value):
        raise InputError(f"AllocationProblem: {what}: expected {count} non-empty strings, got "
                         f"{value!r}")
    names = tuple(value)
    if len(names) != count:
        raise InputError(f"AllocationProblem: {what}: expected {count} names, got "
                         f"{len(names)} ({list(names)})")
    if len(set(names)) != count:
        dup = sorted({n for n in names if names.count(n) > 1})
        raise InputError(f"AllocationProblem: {what}: expected distinct names, got "
                         f"{', '.join(dup)} more than once")
    return names


@dataclass(frozen=True, eq=False)
class AllocationProblem:
    """A control allocation problem: ``B u = v`` with ``lower <= u <= upper``.

    Parameters
    ----------
    B : (n, m) array_like
        Effectiveness (configuration) matrix: row ``j`` is how much each actuator adds to
        controlled quantity ``j``; ``1 <= n <= 6``, ``m >= 1``. Finite.
    lower, upper : (m,) array_like
        Actuator bounds in the actuators' unit (``unit``), ``lower_i <= 0 <= upper_i``,
        and at least one actuator with ``upper_i > lower_i``.
    names : sequence of str, optional
        Actuator names; ``T1..Tm`` if omitted.
    dof_names : sequence of str, optional
        Names of the rows; ``X, Y, Z, K, M, N`` for six rows, ``v1..vn`` otherwise.
    weights : (m,) array_like, optional
        Default effort weights of the actuators (the ``weights`` option of the methods
        that take one, when it is not given); ones if omitted.
    name : str, default "problem"
        Name, for messages.
    unit : str, default "N"
        Unit of the actuator values (thrust [N] for thrusters, e.g. ``"rad"`` for control
        surfaces).
    vehicle : Vehicle, optional
        The vehicle the problem comes from (set by :meth:`from_vehicle`): its thruster
        model gives the bounds under a voltage limit and the voltage map. ``None`` for a raw
        problem.
    preferred : (m,) array_like, optional
        Preferred actuator values ``u_p`` within the bounds (Paparazzi's ``u_pref``): the
        secondary objective of the methods that have one (``sls``, ``mls``: the effort
        ``||W^1/2 (u - u_p)||``; ``qp``, ``fast-qp``: the regulariser
        ``||L (u - u_p)||``) pulls toward it instead of 0. ``None``: 0. A failed actuator
        stays at 0; under a health state whose bounds exclude it, it is clipped to them.
    caps : (2, m) array_like, optional
        For a vehicle's problem, the per-thruster ``thrust_min_N``/``thrust_max_N`` of its
        file (``-inf``/``inf`` where none is given), applied under every health state.

    Raises
    ------
    InputError
        For a wrong shape, a non-finite entry (naming the row or column that holds it),
        bounds with ``lower > upper`` or an interval without 0, or bad names or weights.

    Examples
    --------
    A quadrotor's ``[roll, pitch, yaw, thrust]`` rows with motor thrusts in ``[0, 1]``:

    >>> import numpy as np
    >>> from auvctl.allocation import AllocationProblem, make_allocator
    >>> B = [[-1, 1, 1, -1], [1, -1, 1, -1], [0.05, 0.05, -0.05, -0.05], [1, 1, 1, 1]]
    >>> quad = AllocationProblem(B, np.zeros(4), np.ones(4),
    ...                          dof_names=["roll", "pitch", "yaw", "thrust"])
    >>> make_allocator("qp", quad).allocate([0, 0, 0, 2.0]).thrust.round(6).tolist()
    [0.5, 0.5, 0.5, 0.5]
    """

    B: NDArray[np.float64]
    lower: NDArray[np.float64]
    upper: NDArray[np.float64]
    names: tuple[str, ...] | None = None
    dof_names: tuple[str, ...] | None = None
    weights: NDArray[np.float64] | None = None
    name: str = "problem"
    unit: str = "N"
    vehicle: Vehicle | None = field(default=None, repr=False)
    caps: NDArray[np.float64] | None = field(default=None, repr=False)
    preferred: NDArray[np.float64] | None = None

    def __post_init__(self) -> None:
        B = _float_array(self.B, "B")
        if B.ndim != 2 or B.shape[0] < 1 or B.shape[1] < 1 or B.shape[0] > MAX_ROWS:
            raise InputError(f"AllocationProblem {self.name!r}: B: expected an (n, m) matrix "
                             f"with 1 <= n <= {MAX_ROWS} rows and m >= 1 actuators, got shape "
                             f"{B.shape}")
        n, m = B.shape
        if not np.all(np.isfinite(B)):
            rows = np.flatnonzero(~np.all(np.isfinite(B), axis=1))
            cols = np.flatnonzero(~np.all(np.isfinite(B), axis=0))
            raise InputError(
                f"AllocationProblem {self.name!r}: B: expected finite entries; row(s) "
                f"{', '.join(str(r + 1) for r in rows)} and column(s) "
                f"{', '.join(str(c + 1) for c in cols)} (1-based) hold NaN or infinity")
        lo, hi = _float_array(self.lower, "lower"), _float_array(self.upper, "upper")
        for what, v in (("lower", lo), ("upper", hi)):
            if v.shape != (m,):
                raise InputError(f"AllocationProblem {self.name!r}: {what}: expected {m} "
                                 f"bounds (one per column of B), got shape {v.shape}")
            if not np.all(np.isfinite(v)):
                raise InputError(f"AllocationProblem {self.name!r}: {what}: expected finite "
                                 f"bounds, got {v.tolist()}")
        bad = np.flatnonzero(lo > hi)
        if bad.size:
            i = int(bad[0])
            raise InputError(f"AllocationProblem {self.name!r}: actuator {i + 1}: expected "
                             f"lower <= upper, got lower = {lo[i]:g} > upper = {hi[i]:g}")
        bad = np.flatnonzero((lo > 0) | (hi < 0))
        if bad.size:
            i = int(bad[0])
            raise InputError(f"AllocationProblem {self.name!r}: actuator {i + 1}: expected "
                             f"bounds with lower <= 0 <= upper (a failed actuator delivers "
                             f"0), got [{lo[i]:g}, {hi[i]:g}]")
        if not np.any(hi > lo):
            raise InputError(f"AllocationProblem {self.name!r}: expected at least one "
                             "actuator with upper > lower, got every range empty")
        names = _names(self.names, m, tuple(f"T{i + 1}" for i in range(m)), "names")
        default_dofs = DOF_NAMES if n == 6 else tuple(f"v{j + 1}" for j in range(n))
        dof_names = _names(self.dof_names, n, default_dofs, "dof_names")
        w = None
        if self.weights is not None:
            w = _float_array(self.weights, "weights")
            if w.shape != (m,) or not np.all(np.isfinite(w)) or np.any(w <= 0):
                raise InputError(f"AllocationProblem {self.name!r}: weights: expected {m} "
                                 f"finite positive weights, got {w.tolist()}")
            w = _readonly(w)
        pref = None
        if self.preferred is not None:
            pref = _float_array(self.preferred, "preferred")
            if pref.shape != (m,) or not np.all(np.isfinite(pref)):
                raise InputError(f"AllocationProblem {self.name!r}: preferred: expected {m} "
                                 f"finite values (one per actuator), got {pref.tolist()}")
            bad = np.flatnonzero((pref < lo) | (pref > hi))
            if bad.size:
                i = int(bad[0])
                raise InputError(f"AllocationProblem {self.name!r}: preferred: expected a "
                                 f"value within the bounds of actuator {i + 1} [{lo[i]:g}, "
                                 f"{hi[i]:g}], got {pref[i]:g}")
            pref = _readonly(pref)
        caps = None
        if self.caps is not None:
            caps = _float_array(self.caps, "caps")
            if caps.shape != (2, m) or np.any(caps[0] > 0) or np.any(caps[1] < 0):
                raise InputError(f"AllocationProblem {self.name!r}: caps: expected (2, {m}) "
                                 "bounds with min <= 0 <= max")
            caps = _readonly(caps)
        object.__setattr__(self, "B", _readonly(B))
        object.__setattr__(self, "lower", _readonly(lo))
        object.__setattr__(self, "upper", _readonly(hi))
        object.__setattr__(self, "names", names)
        object.__setattr__(self, "dof_names", dof_names)
        object.__setattr__(self, "weights", w)
        object.__setattr__(self, "caps", caps)
        object.__setattr__(self, "preferred", pref)

    def preferred_within(self, lb: NDArray[np.float64], ub: NDArray[np.float64],
                         working: NDArray[np.bool_]) -> NDArray[np.float64] | None:
        """:attr:`preferred` for one health state: clipped to its bounds ``lb, ub``, 0 for
        an actuator that is not ``working``; ``None`` without a preferred value."""
        if self.preferred is None:
            return None
        return np.where(working, np.clip(self.preferred, lb, ub), 0.0)

    # -- constructors ----------------------------------------------------------------------
    @classmethod
    def from_vehicle(cls, vehicle: Vehicle) -> AllocationProblem:
        """The problem of a vehicle's thrusters (rows ``X, Y, Z, K, M, N``, thrust in N).

        ``B`` is :func:`auvctl.vehicle.configuration_matrix`; the bounds are
        :meth:`auvctl.params.Vehicle.thrust_bounds` at each thruster's ``V_max``.

        Parameters
        ----------
        vehicle : Vehicle
        """
        from ..vehicle import configuration_matrix

        lo, hi = vehicle.thrust_bounds()
        caps = np.array([[t.thrust_min for t in vehicle.thrusters],
                         [t.thrust_max for t in vehicle.thrusters]], dtype=float)
        return cls(configuration_matrix(vehicle.thrusters), lo, hi,
                   names=vehicle.thruster_names, dof_names=DOF_NAMES, name=vehicle.name,
                   unit="N", vehicle=vehicle, caps=caps)

    # -- properties ------------------------------------------------------------------------
    @property
    def n_rows(self) -> int:
        """Number of controlled rows ``n``."""
        return int(self.B.shape[0])

    @property
    def n_actuators(self) -> int:
        """Number of actuators ``m``."""
        return int(self.B.shape[1])

    @property
    def symmetric(self) -> bool:
        """Whether every bound is symmetric, ``lower = -upper``, under every health state."""
        sym = bool(np.array_equal(self.lower, -self.upper))
        if self.caps is not None:
            sym = sym and bool(np.array_equal(self.caps[0], -self.caps[1]))
        return sym

    @property
    def reach(self) -> float:
        """Largest bound magnitude ``max_i max(|lower_i|, |upper_i|)``: the scale the
        scaled solvers divide by."""
        return float(max(np.max(self.upper), np.max(-self.lower)))

    def bounds(self, V_limit: NDArray[np.float64] | None = None
               ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Nominal actuator bounds ``(lower, upper)`` under a voltage limit.

        Parameters
        ----------
        V_limit : (m,) ndarray, optional
            Voltage limit of each drive [V], for a vehicle's problem (the thruster model
            at ``min(V_limit, V_max)``, narrowed by the file's caps). A raw problem has no
            voltage: its bounds do not depend on it. At the vehicle's own ``V_max`` (a
            healthy drive) they are :attr:`lower` and :attr:`upper`, computed once when the
            problem was built, not again.
        """
        if (self.vehicle is None or V_limit is None
                or np.array_equal(V_limit, self.vehicle.V_max)):
            return self.lower, self.upper
        return self.vehicle.thrust_bounds(V_limit)

    def describe(self) -> str:
        """One line: name, shape, rows and whether the bounds are symmetric."""
        kind = "symmetric" if self.symmetric else "asymmetric"
        return (f"{self.name}: {self.n_rows} rows ({', '.join(self.dof_names)}) x "
                f"{self.n_actuators} actuators, {kind} bounds [{self.unit}]")


def parse_problem(data: dict, source_name: str = "<problem>") -> AllocationProblem:
    """Build an :class:`AllocationProblem` from a parsed TOML document.

    The keys: ``B`` (a list of rows, each a list of ``m`` numbers), ``lower`` and ``upper``
    (``m`` numbers each), and optionally ``name``, ``source``, ``unit``, ``names`` (``m``
    strings), ``dof_names`` (one per row) and ``weights`` (``m`` positive numbers). Unknown
    keys are an error.

    Parameters
    ----------
    data : dict
        The document, as :func:`tomllib.load` returns it.
    source_name : str
        Name used in error messages (usually the file name).

    Raises
    ------
    ParameterError
        For a missing, unknown or mistyped key, or a problem :class:`AllocationProblem`
        refuses (its message, prefixed with the file name).
    """
    from ..config import TableReader

    top = TableReader(data, source_name)
    name = top.string("name", Path(source_name).stem)
    top.string("source", "")
    unit = top.string("unit", "N")
    rows_raw = top.raw("B")
    if (not isinstance(rows_raw, list) or not rows_raw
            or not all(isinstance(r, list) for r in rows_raw)):
        raise top.error("B", "a list of rows, each a list of numbers", rows_raw)
    width = len(rows_raw[0])
    if any(len(r) != width for r in rows_raw):
        raise top.error("B", f"rows of equal length (the first has {width})",
                        [len(r) for r in rows_raw])
    B = np.array([TableReader({"row": r}, source_name, f"B[{j}]").vector("row", width)
                  for j, r in enumerate(rows_raw)])
    lower = top.vector("lower", None)
    upper = top.vector("upper", None)
    names = top.raw("names", None)
    dof_names = top.raw("dof_names", None)
    weights = top.vector("weights", None, None, positive=True)
    preferred = top.vector("preferred", None, None)
    top.finish()
    try:
        return AllocationProblem(B, lower, upper, names=names, dof_names=dof_names,
                                 weights=weights, name=name, unit=unit, preferred=preferred)
    except InputError as exc:
        raise ParameterError(f"{source_name}: {exc}") from None


def builtin_problems() -> list[str]:
    """Names of the allocation problems shipped with auvctl (``auvctl/data/problems``):
    published examples (ADMIRE, PX4's quad-x test, Paparazzi's WLS test)."""
    from ..config import builtin_names

    return builtin_names("problems")


def load_problem(name_or_path: str | Path) -> AllocationProblem:
    """Read an allocation problem: a built-in one by name or a TOML file by path
    (see :func:`parse_problem`).

    Parameters
    ----------
    name_or_path : str or pathlib.Path
        A name from :func:`builtin_problems` or the path of a TOML file.

    Raises
    ------
    ParameterError
        If the file is missing, not TOML, or the problem is invalid.

    Examples
    --------
    >>> from auvctl.allocation import load_problem
    >>> load_problem("admire").describe()
    'admire: 3 rows (roll, pitch, yaw) x 4 actuators, asymmetric bounds [rad]'
    """
    from ..config import read_toml, resolve_file

    p = resolve_file("problems", name_or_path)
    return parse_problem(read_toml(p), source_name=p.name)
