"""Full-car vehicle (7 DOF) with anti-roll bars, its presets and its kernel description
(SPEC-vehicles V1, V3, V4).

Coordinates ``q = [z, theta, phi, z_fl, z_fr, z_rl, z_rr]`` are measured from static
equilibrium: body heave at the centre of gravity [m] (up positive), pitch [rad] (nose up
positive), roll [rad] (**left side up positive**) and the four unsprung masses [m] (up positive).
The front axle is ``A`` ahead of the CG, the rear axle ``B`` behind it; the track widths are
``Tf`` and ``Tr``; the CG lies on the vehicle's centre line. Lateral positions ``y`` are positive
to the left.

Body displacement above each corner ``c`` (SPEC-vehicles V1)::

    zb_fl = z + A theta + (Tf/2) phi      zb_fr = z + A theta - (Tf/2) phi
    zb_rl = z - B theta + (Tr/2) phi      zb_rr = z - B theta - (Tr/2) phi

suspension deflection (compression positive) ``s_c = z_c - zb_c`` and force on the body
``Fs_c = Ks_x s_c + Cs_x s_c'`` (``x`` = f or r; the two corners of an axle share their data).
The anti-roll bar of an axle resists the difference between the body roll and the axle's wheel
roll ``psi_f = (z_fl - z_fr)/Tf`` (``psi_r`` likewise) with the torque ``Karb_x (psi_x - phi)`` on
the body and the force pair ``-+Karb_x (psi_x - phi)/Tx`` on the left/right wheel. Both are
derived from the potentials ``Ks_x s_c^2 / 2`` and ``Karb_x (psi_x - phi)^2 / 2``, so the
stiffness matrix is symmetric and the model conserves energy without damping.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, fields

import numpy as np

from ._checks import parameter
from .errors import InputError
from .system import MechanicalSystem, PointTyre, SuspensionElement
from .vehicles import (GRAVITY, PRESETS as HALF_PRESETS, Vehicle, build_vehicle,
                       check_parameters, check_stops, preset_of, vehicle_arguments)

__all__ = ["FullCar", "full_car", "full_car_preset", "FULL_CAR_PRESETS", "FULL_CAR_SYMBOLS",
           "FULL_CAR_OPTIONAL", "CORNERS", "COORDINATES"]

CORNERS = ("fl", "fr", "rl", "rr")
"""Corner names: front left, front right, rear left, rear right."""

COORDINATES = ("heave", "pitch", "roll", "wheel_fl", "wheel_fr", "wheel_rl", "wheel_rr")
"""Names of the entries of ``q``."""

# symbol -> (descriptive attribute, unit, may be zero); the required TOML keys (V1)
FULL_CAR_SYMBOLS = {
    "A": ("cg_to_front_axle", "m", False),
    "B": ("cg_to_rear_axle", "m", False),
    "Tf": ("track_front", "m", False),
    "Tr": ("track_rear", "m", False),
    "Ms": ("sprung_mass", "kg", False),
    "J": ("pitch_inertia", "kg m^2", False),
    "Jx": ("roll_inertia", "kg m^2", False),
    "Mt_f": ("unsprung_mass_front", "kg", False),
    "Mt_r": ("unsprung_mass_rear", "kg", False),
    "Ks_f": ("suspension_stiffness_front", "N/m", False),
    "Ks_r": ("suspension_stiffness_rear", "N/m", False),
    "Cs_f": ("suspension_damping_front", "N s/m", True),
    "Cs_r": ("suspension_damping_rear", "N s/m", True),
    "Kt_f": ("tyre_stiffness_front", "N/m", False),
    "Kt_r": ("tyre_stiffness_rear", "N/m", False),
    "Ct_f": ("tyre_damping_front", "N s/m", True),
    "Ct_r": ("tyre_damping_rear", "N s/m", True),
}

# optional keys -> (descriptive name, unit, default). Defaults: no anti-roll bar, no stops
# (infinite clearance), symmetric damper (None = equal to Cs), no load transfer, seat at the CG.
FULL_CAR_OPTIONAL = {
    "Karb_f": ("anti_roll_bar_front", "N m/rad", 0.0),
    "Karb_r": ("anti_roll_bar_rear", "N m/rad", 0.0),
    "bump_clearance_f": ("bump_stop_clearance_front", "m", math.inf),
    "bump_clearance_r": ("bump_stop_clearance_rear", "m", math.inf),
    "bump_stiffness_f": ("bump_stop_stiffness_front", "N/m", 0.0),
    "bump_stiffness_r": ("bump_stop_stiffness_rear", "N/m", 0.0),
    "rebound_clearance_f": ("rebound_stop_clearance_front", "m", math.inf),
    "rebound_clearance_r": ("rebound_stop_clearance_rear", "m", math.inf),
    "rebound_stiffness_f": ("rebound_stop_stiffness_front", "N/m", 0.0),
    "rebound_stiffness_r": ("rebound_stop_stiffness_rear", "N/m", 0.0),
    "Cs_rebound_f": ("rebound_damping_front", "N s/m", None),
    "Cs_rebound_r": ("rebound_damping_rear", "N s/m", None),
    "h_cg": ("cg_height", "m", 0.0),
    "seat_x": ("seat_ahead_of_cg", "m", 0.0),
    "seat_y": ("seat_left_of_cg", "m", 0.0),
}


def _check_optional(sym, value):
    """Checked value of an optional key (None and inf are the 'absent' defaults)."""
    desc, unit, default = FULL_CAR_OPTIONAL[sym]
    label = f"vehicle parameter {sym} ({desc})"
    if value is None or (value is default):
        return default
    if sym in ("seat_x", "seat_y"):
        if isinstance(value, bool) or not isinstance(value, (int, float, np.floating,
                                                               np.integer)):
            raise InputError(f"{label} must be a number [{unit}], got {value!r}")
        v = float(value)
        if not math.isfinite(v):
            raise InputError(f"{label} must be finite [{unit}], got {v!r}")
        return v
    if sym.startswith(("bump_clearance", "rebound_clearance")):
        if isinstance(value, (int, float)) and not isinstance(value, bool) \
                and math.isinf(value) and value > 0:
            return math.inf
        return parameter(label, value, unit, zero_ok=False)
    # stiffnesses, dampers, h_cg: >= 0
    return parameter(label, value, unit, zero_ok=True)


@dataclass(frozen=True)
class FullCar:
    """Full-car (7 DOF) parameters with the symbols of SPEC-vehicles V1.

    Per-wheel values (not per axle): ``Mt_f`` is the unsprung mass of *one* front wheel, ``Ks_f``
    the suspension stiffness of one front corner, and so on.

    Attributes
    ----------
    A, B : float
        Distances from the centre of gravity to the front and rear axle [m].
    Tf, Tr : float
        Front and rear track widths [m] (wheel centre to wheel centre).
    Ms : float
        Sprung mass [kg].
    J : float
        Body pitch moment of inertia about the CG [kg m^2].
    Jx : float
        Body roll moment of inertia about the CG [kg m^2].
    Mt_f, Mt_r : float
        Unsprung mass of one front / one rear wheel [kg].
    Ks_f, Ks_r : float
        Suspension stiffness of one front / rear corner [N/m].
    Cs_f, Cs_r : float
        Suspension damping of one corner [N s/m] (in compression, if ``Cs_rebound_*`` is given).
    Kt_f, Kt_r : float
        Tyre radial stiffness of one wheel [N/m].
    Ct_f, Ct_r : float
        Tyre damping of one wheel [N s/m].
    Karb_f, Karb_r : float
        Anti-roll bar stiffness of the axle [N m/rad], default 0 (no bar).
    bump_clearance_f, bump_clearance_r : float
        Free suspension compression before the bump stop [m], default inf (no stop).
    bump_stiffness_f, bump_stiffness_r : float
        Bump-stop stiffness [N/m], default 0.
    rebound_clearance_f, rebound_clearance_r : float
        Free suspension extension before the rebound stop [m], default inf (no stop).
    rebound_stiffness_f, rebound_stiffness_r : float
        Rebound-stop stiffness [N/m], default 0.
    Cs_rebound_f, Cs_rebound_r : float or None
        Damping in extension [N s/m]; None (default) means equal to ``Cs_f`` / ``Cs_r``.
    h_cg : float
        Height of the CG above the road [m] for the longitudinal load transfer of a speed
        profile (SPEC-vehicles V4); 0 (default) disables it.
    seat_x, seat_y : float
        Position of the driver's seat from the CG [m]: ahead (``seat_x`` > 0) and to the left
        (``seat_y`` > 0); default the CG. Comfort (ISO 2631-1) is evaluated there.
    name : str
        Label.
    """

    A: float
    B: float
    Tf: float
    Tr: float
    Ms: float
    J: float
    Jx: float
    Mt_f: float
    Mt_r: float
    Ks_f: float
    Ks_r: float
    Cs_f: float
    Cs_r: float
    Kt_f: float
    Kt_r: float
    Ct_f: float
    Ct_r: float
    Karb_f: float = 0.0
    Karb_r: float = 0.0
    bump_clearance_f: float = math.inf
    bump_clearance_r: float = math.inf
    bump_stiffness_f: float = 0.0
    bump_stiffness_r: float = 0.0
    rebound_clearance_f: float = math.inf
    rebound_clearance_r: float = math.inf
    rebound_stiffness_f: float = 0.0
    rebound_stiffness_r: float = 0.0
    Cs_rebound_f: float | None = None
    Cs_rebound_r: float | None = None
    h_cg: float = 0.0
    seat_x: float = 0.0
    seat_y: float = 0.0
    name: str = "full-car"

    def __post_init__(self):
        check_parameters(self, FULL_CAR_SYMBOLS)
        for sym in FULL_CAR_OPTIONAL:
            object.__setattr__(self, sym, _check_optional(sym, getattr(self, sym)))
        # an absent stop: infinite clearance, zero stiffness
        check_stops(self, ("_f", "_r"), has_clearance=math.isfinite,
                    has_stiffness=lambda k: k > 0)
        if not isinstance(self.name, str):
            raise InputError(f"vehicle name must be a string, got {self.name!r}")

    # ------------------------------------------------------------------ geometry
    @property
    def wheelbase(self) -> float:
        """Wheelbase ``L = A + B`` [m]."""
        return self.A + self.B

    @property
    def sprung_mass(self) -> float:
        """``Ms`` [kg]."""
        return self.Ms

    @property
    def tyre_offsets(self) -> dict:
        """Distance of each wheel behind the front axle [m]: ``{fl: 0, fr: 0, rl: L, rr: L}``."""
        L = self.wheelbase
        return {"fl": 0.0, "fr": 0.0, "rl": L, "rr": L}

    def corner_positions(self) -> np.ndarray:
        """Longitudinal (ahead of the CG) and lateral (left of the CG) position of each corner
        [m], shape (4, 2), rows ``fl, fr, rl, rr``."""
        A, B, hf, hr = self.A, self.B, self.Tf / 2, self.Tr / 2
        return np.array([[A, hf], [A, -hf], [-B, hr], [-B, -hr]])

    def _axle(self, corner_index):
        return "f" if corner_index < 2 else "r"

    def _axle_value(self, sym, corner_index):
        return getattr(self, f"{sym}_{self._axle(corner_index)}")

    @property
    def static_loads(self) -> tuple[float, float, float, float]:
        """Static wheel loads ``(Fst_fl, Fst_fr, Fst_rl, Fst_rr)`` [N]: the lever rule with equal
        left/right shares, ``Fst_f = Ms g B / (2 L) + Mt_f g``, ``Fst_r = Ms g A / (2 L) +
        Mt_r g`` (SPEC-vehicles V1)."""
        L, Ms = self.wheelbase, self.Ms
        f = Ms * GRAVITY * self.B / (2 * L) + self.Mt_f * GRAVITY
        r = Ms * GRAVITY * self.A / (2 * L) + self.Mt_r * GRAVITY
        return (f, f, r, r)

    def deflection_rows(self) -> np.ndarray:
        """Rows ``g_c`` with ``s_c = g_c . q`` (suspension compression, positive) [m per unit
        coordinate], shape (4, 7), rows ``fl, fr, rl, rr``."""
        G = np.zeros((4, 7))
        for i, (a, y) in enumerate(self.corner_positions()):
            G[i, :3] = (-1.0, -a, -y)
            G[i, 3 + i] = 1.0
        return G

    def anti_roll_rows(self) -> np.ndarray:
        """Rows ``h_x`` with ``psi_x - phi = h_x . q`` [rad per unit coordinate] for the front
        and rear bar, shape (2, 7)."""
        H = np.zeros((2, 7))
        H[0, 2], H[0, 3], H[0, 4] = -1.0, 1.0 / self.Tf, -1.0 / self.Tf
        H[1, 2], H[1, 5], H[1, 6] = -1.0, 1.0 / self.Tr, -1.0 / self.Tr
        return H

    # ------------------------------------------------------------------ matrices
    def mass_matrix(self) -> np.ndarray:
        """``M = diag(Ms, J, Jx, Mt_f, Mt_f, Mt_r, Mt_r)`` [kg, kg m^2], shape (7, 7)."""
        return np.diag([self.Ms, self.J, self.Jx, self.Mt_f, self.Mt_f, self.Mt_r, self.Mt_r])

    def _assemble(self, springs, bars, tyres, contact):
        G = self.deflection_rows()
        K = np.einsum("c,ci,cj->ij", np.asarray(springs, float), G, G)
        H = self.anti_roll_rows()
        K += np.einsum("a,ai,aj->ij", np.asarray(bars, float), H, H)
        for i, (k, c) in enumerate(zip(tyres, contact)):
            if c:
                K[3 + i, 3 + i] += k
        return K

    def stiffness_matrix(self, contact=(True, True, True, True)) -> np.ndarray:
        """Stiffness matrix ``K`` [N/m, N, N m] of the linear suspension, anti-roll bars and
        the tyres in contact, shape (7, 7).

        Parameters
        ----------
        contact : sequence of 4 bool
            Whether each tyre (``fl, fr, rl, rr``) touches the road; an airborne tyre adds
            nothing. Stops are not included (they switch; see :meth:`system`).
        """
        return self._assemble([self.Ks_f, self.Ks_f, self.Ks_r, self.Ks_r],
                              [self.Karb_f, self.Karb_r],
                              [self.Kt_f, self.Kt_f, self.Kt_r, self.Kt_r], contact)

    def damping_matrix(self, contact=(True, True, True, True)) -> np.ndarray:
        """Damping matrix ``C`` [N s/m, N s, N m s] with the compression dampers ``Cs`` and the
        tyre dampers of the tyres in contact, shape (7, 7)."""
        return self._assemble([self.Cs_f, self.Cs_f, self.Cs_r, self.Cs_r], [0.0, 0.0],
                              [self.Ct_f, self.Ct_f, self.Ct_r, self.Ct_r], contact)

    def natural_modes(self) -> tuple[np.ndarray, np.ndarray]:
        """Undamped natural frequencies [Hz] (ascending, shape (7,)) and mode shapes (columns,
        mass-normalised, shape (7, 7)) with all four tyres in contact."""
        from scipy.linalg import eigh
        w2, modes = eigh(self.stiffness_matrix(), self.mass_matrix())
        return np.sqrt(np.clip(w2, 0.0, None)) / (2 * np.pi), modes

    def natural_frequencies(self) -> np.ndarray:
        """Undamped natural frequencies [Hz] with all tyres in contact, ascending, shape (7,)."""
        return self.natural_modes()[0]

    # ------------------------------------------------------------------ kernel description
    def elements(self) -> tuple:
        """The switching suspension elements (stops, asymmetric dampers) per corner."""
        out = []
        G = self.deflection_rows()
        for i, corner in enumerate(CORNERS):
            cs = self._axle_value("Cs", i)
            cr = self._axle_value("Cs_rebound", i)
            el = SuspensionElement(
                name=corner, g=tuple(G[i]), damping=cs,
                damping_rebound=cs if cr is None else cr,
                bump_clearance=self._axle_value("bump_clearance", i),
                bump_stiffness=self._axle_value("bump_stiffness", i),
                rebound_clearance=self._axle_value("rebound_clearance", i),
                rebound_stiffness=self._axle_value("rebound_stiffness", i))
            if el.is_active:
                out.append(el)
        return tuple(out)

    def tyres(self) -> tuple:
        """The four point tyres: ``fl, fr`` at offset 0, ``rl, rr`` at offset ``L``; lateral
        ``+-T/2`` (left positive); sides ``left``/``right``."""
        Fst = self.static_loads
        L = self.wheelbase
        out = []
        for i, corner in enumerate(CORNERS):
            x = self._axle(i)
            half = (self.Tf if x == "f" else self.Tr) / 2
            left = corner.endswith("l")
            out.append(PointTyre(name=corner, dof=3 + i, stiffness=getattr(self, f"Kt_{x}"),
                                 damping=getattr(self, f"Ct_{x}"), static_load=Fst[i],
                                 offset=0.0 if x == "f" else L,
                                 lateral=half if left else -half,
                                 side="left" if left else "right"))
        return tuple(out)

    def system(self) -> MechanicalSystem:
        """This vehicle as the kernels integrate it (:class:`bumpsim.system.MechanicalSystem`):
        ``M``, ``K`` and ``C`` without the tyres, the four point tyres, the switching elements
        and the load transfer ``Ms h_cg`` on the pitch coordinate (SPEC-vehicles V4)."""
        none = (False,) * 4
        b = np.zeros(7)
        b[1] = self.Ms * self.h_cg
        return MechanicalSystem(mass=self.mass_matrix(), stiffness=self.stiffness_matrix(none),
                                damping=self.damping_matrix(none), tyres=self.tyres(),
                                elements=self.elements(), coordinates=COORDINATES,
                                load_transfer=b)

    def tyre_roads(self, profile, contact="point", tyre=None, lateral_offset=0.0) -> tuple:
        """The road under each tyre (``fl, fr, rl, rr``) of this car running with its centre
        line at ``y = lateral_offset`` [m] (positive to the left): each wheel gets
        ``profile.wheel_profile(lateral_offset +- T/2, side)`` (SPEC-vehicles V2). A one-track
        profile is every wheel's road; a measured two-track road gives its left and right
        tracks whatever the offset.

        Raises
        ------
        InputError
            For a contact model other than the point contact (the enveloping models are
            defined for the half car's axles), or a non-finite offset.
        """
        if not (isinstance(contact, str) and contact == "point"):
            raise InputError(f"contact model {contact!r} is available for the half car only; "
                             f"the full car uses point tyres")
        try:
            off = float(lateral_offset)
        except (TypeError, ValueError):
            raise InputError(f"lateral offset must be a number [m], got "
                             f"{lateral_offset!r}") from None
        if not math.isfinite(off):
            raise InputError(f"lateral offset must be finite [m], got {lateral_offset!r}")
        return tuple(profile.wheel_profile(off + t.lateral, t.side) for t in self.tyres())

    def seat_acceleration(self, qddot) -> np.ndarray:
        """Vertical acceleration of the body at the driver's seat [m/s^2]:
        ``z'' + seat_x theta'' + seat_y phi''`` (small angles; ``qddot`` shape (n, 7))."""
        a = np.asarray(qddot, dtype=float)
        return a[:, 0] + self.seat_x * a[:, 1] + self.seat_y * a[:, 2]

    # ------------------------------------------------------------------ conversions
    def to_dict(self, *, all_keys=False) -> dict:
        """Symbols -> values (plus ``model = "full-car"`` and ``name``); optional keys only
        where they differ from their default unless ``all_keys``."""
        d = {"model": "full-car", "name": self.name}
        d.update({k: getattr(self, k) for k in FULL_CAR_SYMBOLS})
        for k, (_, _, default) in FULL_CAR_OPTIONAL.items():
            v = getattr(self, k)
            if all_keys or v != default:
                d[k] = v
        return d

    @classmethod
    def from_dict(cls, data: dict, *, source: str = "vehicle") -> "FullCar":
        """Build a full car from a mapping of V1 symbols (plus optional keys and ``name``;
        a ``model`` key, if present, must be ``"full-car"``).

        Raises
        ------
        InputError
            Naming the first missing, unknown or bad key.
        """
        data = dict(data)
        model = data.pop("model", "full-car")
        if model != "full-car":
            raise InputError(f"{source}: model {model!r} is not a full car")
        return build_vehicle(cls, vehicle_arguments(
            data, FULL_CAR_SYMBOLS, FULL_CAR_OPTIONAL, source=source, default_name="full-car",
            model="full car"), source=source)

    def describe(self) -> str:
        """A listing: symbol, descriptive name, value, unit."""
        lines = [f"{self.name} (full car, 7 DOF)"]
        for sym, (desc, unit, _) in FULL_CAR_SYMBOLS.items():
            lines.append(f"  {sym:20s} {desc:30s} {getattr(self, sym):>14.6g} {unit}")
        for sym, (desc, unit, default) in FULL_CAR_OPTIONAL.items():
            v = getattr(self, sym)
            if v != default:
                lines.append(f"  {sym:20s} {desc:30s} {v:>14.6g} {unit}")
        return "\n".join(lines)

    def replace(self, **changes) -> "FullCar":
        """A copy with some parameters changed (validated again)."""
        d = {f.name: getattr(self, f.name) for f in fields(self)}
        d.update(changes)
        return FullCar(**d)

    # descriptive aliases (read-only), so the public API reads in words
    cg_to_front_axle = property(lambda self: self.A, doc="``A`` [m]")
    cg_to_rear_axle = property(lambda self: self.B, doc="``B`` [m]")
    track_front = property(lambda self: self.Tf, doc="``Tf`` [m]")
    track_rear = property(lambda self: self.Tr, doc="``Tr`` [m]")
    pitch_inertia = property(lambda self: self.J, doc="``J`` [kg m^2]")
    roll_inertia = property(lambda self: self.Jx, doc="``Jx`` [kg m^2]")
    unsprung_mass_front = property(lambda self: self.Mt_f, doc="``Mt_f`` [kg] (one wheel)")
    unsprung_mass_rear = property(lambda self: self.Mt_r, doc="``Mt_r`` [kg] (one wheel)")
    suspension_stiffness_front = property(lambda self: self.Ks_f, doc="``Ks_f`` [N/m]")
    suspension_stiffness_rear = property(lambda self: self.Ks_r, doc="``Ks_r`` [N/m]")
    suspension_damping_front = property(lambda self: self.Cs_f, doc="``Cs_f`` [N s/m]")
    suspension_damping_rear = property(lambda self: self.Cs_r, doc="``Cs_r`` [N s/m]")
    tyre_stiffness_front = property(lambda self: self.Kt_f, doc="``Kt_f`` [N/m]")
    tyre_stiffness_rear = property(lambda self: self.Kt_r, doc="``Kt_r`` [N/m]")
    tyre_damping_front = property(lambda self: self.Ct_f, doc="``Ct_f`` [N s/m]")
    tyre_damping_rear = property(lambda self: self.Ct_r, doc="``Ct_r`` [N s/m]")
    anti_roll_bar_front = property(lambda self: self.Karb_f, doc="``Karb_f`` [N m/rad]")
    anti_roll_bar_rear = property(lambda self: self.Karb_r, doc="``Karb_r`` [N m/rad]")
    cg_height = property(lambda self: self.h_cg, doc="``h_cg`` [m]")


# half-car V3 keys (numbered 1/2) -> full-car keys (_f/_r), and whether the value is per axle
# (halved for one wheel) or a geometric clearance (kept)
_HALF_V3 = {"bump_clearance": False, "rebound_clearance": False, "bump_stiffness": True,
            "rebound_stiffness": True, "Cs_rebound": True}


def full_car(half: Vehicle, *, Tf: float, Tr: float, Jx: float, name: str | None = None,
             **extra) -> FullCar:
    """The full car of a half car (SPEC-vehicles V1).

    Every per-axle mass, stiffness and damper of the half car is halved for one wheel
    (``Mt_f = Mt1/2``, ``Ks_f = Ks1/2``, ``Kt_f = Kt1/2``, ...; stop stiffnesses and rebound
    dampers too, clearances kept); ``Ms = Ms1 + Ms2`` and ``J`` are kept. On a road whose two
    tracks are identical (and no anti-roll bar), the full car's per-axle force sums equal the
    half car's forces.

    Parameters
    ----------
    half : Vehicle
        Half-car parameters (paper Table 1 symbols).
    Tf, Tr : float
        Track widths [m].
    Jx : float
        Body roll moment of inertia [kg m^2].
    name : str, optional
        Label; default ``"<half name>-full"``.
    **extra
        Further full-car keys (``Karb_f``, ``h_cg``, ``seat_x``, ...).
    """
    if not isinstance(half, Vehicle):
        raise InputError(f"full_car() needs a half car (bumpsim.Vehicle), got "
                         f"{type(half).__name__}")
    d = {"A": half.A, "B": half.B, "Tf": Tf, "Tr": Tr, "Ms": half.Ms1 + half.Ms2, "J": half.J,
         "Jx": Jx}
    for sym in ("Mt", "Ks", "Cs", "Kt", "Ct"):
        d[f"{sym}_f"] = getattr(half, f"{sym}1") / 2
        d[f"{sym}_r"] = getattr(half, f"{sym}2") / 2
    # the half car's nonlinear elements (SPEC-vehicles V3), where it has them
    for key, per_axle in _HALF_V3.items():
        for n, x in (("1", "f"), ("2", "r")):
            v = getattr(half, f"{key}{n}", None)
            if v is None or (isinstance(v, float) and math.isinf(v)):
                continue
            d[f"{key}_{x}"] = v / 2 if per_axle else v
    if getattr(half, "h_cg", None):
        d["h_cg"] = half.h_cg
    d.update(extra)
    d["name"] = name if name is not None else f"{half.name}-full"
    return FullCar(**d)


# ---------------------------------------------------------------------------- presets
# Track widths and roll inertias of comparable vehicles (the paper gives none). The roll
# inertia is carried over as the source's roll radius of gyration k_x = sqrt(Ixx / m_s),
# applied to the paper's sprung mass: Jx = Ms * Ixx_src / m_s_src.
#
# Passenger car: CommonRoad vehicle models (Althoff, Koschi, Manzinger, "CommonRoad: Composable
# benchmarks for motion planning on roads", IEEE IV 2017; vehicle parameter set 2, a BMW 320i,
# from the US DOT vehicle dynamics data): sprung mass 66.17221 lb s^2/ft = 965.72 kg, roll
# inertia of the sprung mass 152.871 lb ft s^2 = 207.27 kg m^2, track 4.55 ft = 1.387 m (front)
# and 4.475 ft = 1.364 m (rear). Its sprung mass and pitch inertia (1566 kg m^2) are close to the
# paper's car (897 kg, 1631 kg m^2).
_CAR_SRC_MS = 4.4482216152605 / 0.3048 * 66.17221          # [kg]
_CAR_SRC_IXX = 4.4482216152605 * 0.3048 * 152.871          # [kg m^2]
# Heavy truck: the two-axle truck of the GOPS vehicle-dynamics environments (Intelligent
# Driving Laboratory, Tsinghua University; github.com/Intelligent-Driving-Laboratory/GOPS,
# parameter set VehicleDynamicsData_2A, TruckSim-derived): sprung mass 4455 kg, roll inertia of
# the sprung mass 2283.9 kg m^2, pitch 35402.8 kg m^2, track 2.03 m, wheelbase 5.0 m; the
# paper's truck has 6460.69 kg, 46438.8 kg m^2 and 6.09 m.
_TRUCK_SRC_MS = 4455.0
_TRUCK_SRC_IXX = 2283.9

_car = HALF_PRESETS["passenger-car"]
_truck = HALF_PRESETS["heavy-truck"]
FULL_CAR_PRESETS = {
    "passenger-car-full": full_car(
        _car, Tf=round(0.3048 * 4.55, 3), Tr=round(0.3048 * 4.475, 3),
        Jx=round((_car.Ms1 + _car.Ms2) * _CAR_SRC_IXX / _CAR_SRC_MS, 1),
        name="passenger-car-full"),
    "heavy-truck-full": full_car(
        _truck, Tf=2.03, Tr=2.03,
        Jx=round((_truck.Ms1 + _truck.Ms2) * _TRUCK_SRC_IXX / _TRUCK_SRC_MS, 1),
        name="heavy-truck-full"),
}
"""Full-car presets: the paper's half cars through :func:`full_car` with track widths and roll
inertias of comparable vehicles (see the comments in the source and ``docs/vehicles.md``):

* ``passenger-car-full``: ``Tf = 1.387 m``, ``Tr = 1.364 m``, ``Jx = 192.5 kg m^2``
  (CommonRoad vehicle 2, BMW 320i; roll radius of gyration 0.463 m);
* ``heavy-truck-full``: ``Tf = Tr = 2.03 m``, ``Jx = 3312.1 kg m^2`` (GOPS two-axle truck;
  roll radius of gyration 0.716 m).
"""


def full_car_preset(name: str) -> FullCar:
    """A full-car preset by name (``passenger-car-full``, ``heavy-truck-full``).

    Raises
    ------
    InputError
        For an unknown name, listing the known ones.
    """
    return preset_of(FULL_CAR_PRESETS, name, "full-car")
