"""A vehicle as the kernels see it: a linear mechanical system with unilateral point tyres and
piecewise-linear suspension elements (SPEC 4, SPEC-vehicles V1, V3).

Every vehicle model (quarter car, half car, full car) describes itself as a
:class:`MechanicalSystem`; the integrators know nothing else. The equations of motion are

    M q'' + C q' + K q = sum over tyres of e_dof * (Fc - Fst)
                         - sum over elements of g * f_element(s, s')
                         + b * a(t)

with ``q`` the generalised coordinates measured from static equilibrium (up positive),
``M, K, C`` the mass, stiffness and damping of the suspension and body (tyres excluded),
``Fc`` the contact force of each tyre (SPEC 4), ``s = g . q`` the deflection (compression
positive) of each nonlinear element and ``b * a(t)`` the load transfer of a driver's
acceleration ``a(t)`` (SPEC-vehicles V4).

Between switches the system is linear: a tyre in contact adds ``Kt`` and ``Ct`` on its
coordinate's diagonal and the load ``Kt Z + Ct Z'``; airborne it adds the load ``-Fst``. An
element on a stop adds the stiffness ``k g g^T`` and the constant load ``k c g`` (bump, clearance
``c``) or ``-k c g`` (rebound); a damper in extension adds ``(Cs_rebound - Cs) g g^T``.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

__all__ = ["PointTyre", "SuspensionElement", "MechanicalSystem"]


@dataclass(frozen=True)
class PointTyre:
    """One unilateral point tyre (SPEC 4).

    Attributes
    ----------
    name : str
        Its label in tables and column names: ``"front"``, ``"rear"`` (half car), ``"fl"``,
        ``"fr"``, ``"rl"``, ``"rr"`` (full car), ``"wheel"`` (quarter car).
    dof : int
        Index in ``q`` of the unsprung mass the tyre carries.
    stiffness : float
        Radial stiffness ``Kt`` [N/m].
    damping : float
        Radial damping ``Ct`` [N s/m].
    static_load : float
        Static wheel load ``Fst`` [N] (> 0).
    offset : float
        Distance of the wheel behind the front axle [m]: 0 for front wheels, the wheelbase
        ``L`` for rear wheels. The wheel is at ``x_i(t) = x_front(t) - offset``.
    lateral : float
        Lateral position of the wheel from the vehicle's centre line [m], positive to the left
        (``+T/2`` left wheels, ``-T/2`` right wheels, 0 for half and quarter cars).
    side : str
        Which track of a two-track road the wheel runs on: ``"left"``, ``"right"`` or
        ``"centre"`` (half and quarter cars).
    """

    name: str
    dof: int
    stiffness: float
    damping: float
    static_load: float
    offset: float = 0.0
    lateral: float = 0.0
    side: str = "centre"


@dataclass(frozen=True)
class SuspensionElement:
    """Piecewise-linear suspension element on the deflection ``s = g . q`` (SPEC-vehicles V3).

    The linear spring ``Ks`` and the compression damper ``Cs`` of the suspension are part of the
    system's ``K`` and ``C``; this element adds what switches:

    * bump stop: ``bump_stiffness * (s - bump_clearance)`` for ``s > bump_clearance``;
    * rebound stop: ``rebound_stiffness * (s + rebound_clearance)`` for ``s < -rebound_clearance``;
    * asymmetric damper: ``(damping_rebound - damping) * s'`` for ``s' < 0``.

    Attributes
    ----------
    name : str
        Label of the suspension (``"front"``, ``"rear"``, ``"fl"``, ...).
    g : tuple of float
        Deflection row, ``s = g . q`` [m per unit coordinate], compression positive.
    damping : float
        ``Cs`` in compression [N s/m] (already in the system's ``C``).
    damping_rebound : float
        ``Cs_rebound`` in extension [N s/m]; equal to ``damping`` for a symmetric damper.
    bump_clearance, rebound_clearance : float
        Free travel before the stop [m], from static equilibrium; ``inf`` when absent.
    bump_stiffness, rebound_stiffness : float
        Stop stiffness [N/m]; 0 when absent.
    """

    name: str
    g: tuple
    damping: float
    damping_rebound: float
    bump_clearance: float = math.inf
    bump_stiffness: float = 0.0
    rebound_clearance: float = math.inf
    rebound_stiffness: float = 0.0

    @property
    def has_bump_stop(self) -> bool:
        return math.isfinite(self.bump_clearance) and self.bump_stiffness > 0

    @property
    def has_rebound_stop(self) -> bool:
        return math.isfinite(self.rebound_clearance) and self.rebound_stiffness > 0

    @property
    def is_asymmetric(self) -> bool:
        return self.damping_rebound != self.damping

    @property
    def is_active(self) -> bool:
        """Whether the element can switch at all (else it is the linear suspension)."""
        return self.has_bump_stop or self.has_rebound_stop or self.is_asymmetric


@dataclass(frozen=True)
class MechanicalSystem:
    """A vehicle as the kernels integrate it (see the module docstring).

    Attributes
    ----------
    mass, stiffness, damping : ndarray, shape (n, n)
        ``M`` [kg, kg m^2], ``K`` and ``C`` of the body and suspension, tyres excluded.
    tyres : tuple of PointTyre
    elements : tuple of SuspensionElement
        Only the elements that can switch; may be empty.
    coordinates : tuple of str
        Names of the entries of ``q`` (e.g. ``("heave", "pitch", "wheel_front", "wheel_rear")``).
    load_transfer : ndarray, shape (n,)
        Generalised force per unit longitudinal acceleration [N s^2/m, N s^2]: the pitch moment
        ``Ms * h_cg * a`` of SPEC-vehicles V4 is ``load_transfer[pitch] = Ms * h_cg``. Zeros
        when the vehicle has no ``h_cg``.
    cg_offset : float
        Distance of the body's centre of gravity behind the front axle [m] (``A`` of the half
        and full car; 0 for a quarter car, whose body is above its wheel). The body point above
        a tyre is ``cg_offset - offset`` ahead of the CG and ``lateral`` to its left
        (:meth:`body_point`).
    wheelbase : float
        ``L`` [m], the largest tyre offset.
    """

    mass: np.ndarray
    stiffness: np.ndarray
    damping: np.ndarray
    tyres: tuple
    elements: tuple = ()
    coordinates: tuple = ()
    load_transfer: np.ndarray = field(default=None)
    cg_offset: float = 0.0

    def __post_init__(self):
        n = np.asarray(self.mass).shape[0]
        for name in ("mass", "stiffness", "damping"):
            a = np.ascontiguousarray(getattr(self, name), dtype=float)
            if a.shape != (n, n):
                raise ValueError(f"{name} must be ({n}, {n}), got {a.shape}")
            object.__setattr__(self, name, a)
        if self.load_transfer is None:
            object.__setattr__(self, "load_transfer", np.zeros(n))
        object.__setattr__(self, "tyres", tuple(self.tyres))
        object.__setattr__(self, "elements", tuple(self.elements))
        for t in self.tyres:
            if not 0 <= t.dof < n:
                raise ValueError(f"tyre {t.name!r}: dof {t.dof} outside 0..{n - 1}")

    @property
    def n_dof(self) -> int:
        return self.mass.shape[0]

    @property
    def wheelbase(self) -> float:
        return max((t.offset for t in self.tyres), default=0.0)

    #: Names of the body's rigid-body coordinates: vertical at the CG (up), pitch (nose up),
    #: roll (left side up), SPEC 2 and SPEC-vehicles V1.
    HEAVE_NAMES = ("heave", "body")

    def body_point(self, x=0.0, y=0.0) -> np.ndarray:
        """Row ``r`` (shape (n_dof,)) of the vertical displacement of the body point ``x`` [m]
        ahead of the CG and ``y`` [m] to its left: ``r . q = z + x theta + y phi`` (small
        angles; a coordinate the system does not have, e.g. roll of a half car, contributes
        nothing). Applied to ``q''`` it gives the point's vertical acceleration.

        Raises
        ------
        ValueError
            When the system has no body heave coordinate (``heave`` or ``body``).
        """
        names = list(self.coordinates)
        r = np.zeros(self.n_dof)
        heave = next((names.index(h) for h in self.HEAVE_NAMES if h in names), None)
        if heave is None:
            raise ValueError(f"the system has no body heave coordinate (one of "
                             f"{', '.join(self.HEAVE_NAMES)}), got {tuple(names)}")
        r[heave] = 1.0
        for name, arm in (("pitch", x), ("roll", y)):
            if name in names:
                r[names.index(name)] += float(arm)
        return r

    def tyre_body_points(self) -> dict:
        """``{tyre name: body_point row}``: the body point above each tyre."""
        return {t.name: self.body_point(self.cg_offset - t.offset, t.lateral)
                for t in self.tyres}

    def tyre_stiffness_matrix(self, contact) -> np.ndarray:
        """``K`` plus ``Kt`` of every tyre in contact (``contact`` one bool per tyre)."""
        K = self.stiffness.copy()
        for t, c in zip(self.tyres, contact):
            if c:
                K[t.dof, t.dof] += t.stiffness
        return K

    def tyre_damping_matrix(self, contact) -> np.ndarray:
        """``C`` plus ``Ct`` of every tyre in contact."""
        C = self.damping.copy()
        for t, c in zip(self.tyres, contact):
            if c:
                C[t.dof, t.dof] += t.damping
        return C
