"""Half-car vehicle parameters, the paper's presets (Table 1) and the system matrices (Eq. 1, 3).

Coordinates ``q = [z, theta, z1, z2]`` are measured from static equilibrium: body heave at the
centre of gravity [m] (up positive), body pitch [rad] (nose up positive), front and rear unsprung
mass displacements [m] (up positive). The front axle is ``A`` ahead of the CG, the rear axle ``B``
behind it.
"""
from __future__ import annotations

from dataclasses import dataclass, fields

import numpy as np

from ._checks import parameter
from .errors import InputError

__all__ = ["Vehicle", "vehicle_preset", "PRESETS", "GRAVITY", "SYMBOLS", "OPTIONAL"]

GRAVITY = 9.81
"""Gravitational acceleration [m/s^2] (SPEC 2)."""

# symbol -> (descriptive attribute, unit, may be zero)
SYMBOLS = {
    "A": ("cg_to_front_axle", "m", False),
    "B": ("cg_to_rear_axle", "m", False),
    "Ms1": ("sprung_mass_front", "kg", False),
    "Ms2": ("sprung_mass_rear", "kg", False),
    "Mt1": ("unsprung_mass_front", "kg", False),
    "Mt2": ("unsprung_mass_rear", "kg", False),
    "J": ("pitch_inertia", "kg m^2", False),
    "Ks1": ("suspension_stiffness_front", "N/m", False),
    "Ks2": ("suspension_stiffness_rear", "N/m", False),
    "Kt1": ("tyre_stiffness_front", "N/m", False),
    "Kt2": ("tyre_stiffness_rear", "N/m", False),
    "Cs1": ("suspension_damping_front", "N s/m", True),
    "Cs2": ("suspension_damping_rear", "N s/m", True),
    "Ct1": ("tyre_damping_front", "N s/m", True),
    "Ct2": ("tyre_damping_rear", "N s/m", True),
}


# optional keys (SPEC-vehicles V3, V4) -> (descriptive attribute, unit, may be zero); absent
# (None) by default: no stop, symmetric damper, no load transfer
OPTIONAL = {
    "bump_clearance1": ("bump_stop_clearance_front", "m", False),
    "bump_stiffness1": ("bump_stop_stiffness_front", "N/m", False),
    "rebound_clearance1": ("rebound_stop_clearance_front", "m", False),
    "rebound_stiffness1": ("rebound_stop_stiffness_front", "N/m", False),
    "Cs_rebound1": ("rebound_damping_front", "N s/m", True),
    "bump_clearance2": ("bump_stop_clearance_rear", "m", False),
    "bump_stiffness2": ("bump_stop_stiffness_rear", "N/m", False),
    "rebound_clearance2": ("rebound_stop_clearance_rear", "m", False),
    "rebound_stiffness2": ("rebound_stop_stiffness_rear", "N/m", False),
    "Cs_rebound2": ("rebound_damping_rear", "N s/m", True),
    "h_cg": ("cg_height", "m", True),
}


# ------------------------------------------------------------------ parameter validation
# one set of rules and one wording for every vehicle model (half car here, full car in
# bumpsim.fullcar): symbol tables map a symbol to (descriptive name, unit, may be zero)
def check_parameters(obj, symbols, *, skip_absent=False) -> None:
    """Replace each parameter ``symbols`` names on the frozen dataclass ``obj`` by its checked
    float (:func:`bumpsim._checks.parameter`: a number, finite, > 0 or >= 0 if it may be zero).

    Parameters
    ----------
    obj : dataclass instance
    symbols : dict
        ``symbol -> (descriptive name, unit, may be zero)``.
    skip_absent : bool
        Leave a parameter that is None (an optional one not given) as it is.
    """
    for sym, (desc, unit, zero_ok) in symbols.items():
        value = getattr(obj, sym)
        if skip_absent and value is None:
            continue
        object.__setattr__(obj, sym, parameter(f"vehicle parameter {sym} ({desc})", value, unit,
                                               zero_ok))


def check_stops(obj, suffixes, *, has_clearance, has_stiffness) -> None:
    """A suspension stop has both a clearance [m] and a stiffness [N/m], or neither.

    Parameters
    ----------
    obj : dataclass instance
        With the attributes ``bump_clearance<s>``, ``bump_stiffness<s>``,
        ``rebound_clearance<s>``, ``rebound_stiffness<s>`` for each suffix ``s``.
    suffixes : iterable of str
        ``("1", "2")`` (half car) or ``("_f", "_r")`` (full car).
    has_clearance, has_stiffness : callable
        Whether a value means "given" (the models mark an absent stop differently).

    Raises
    ------
    InputError
        Naming the key given and the key missing.
    """
    for n in suffixes:
        for kind in ("bump", "rebound"):
            ck, kk = f"{kind}_clearance{n}", f"{kind}_stiffness{n}"
            c_given, k_given = has_clearance(getattr(obj, ck)), has_stiffness(getattr(obj, kk))
            if c_given != k_given:
                given, missing = (ck, kk) if c_given else (kk, ck)
                raise InputError(f"vehicle parameter {given} needs {missing} as well (a "
                                 f"{kind} stop has a clearance [m] and a stiffness [N/m])")


def vehicle_arguments(data, required, optional, *, source, default_name, model="") -> dict:
    """The keyword arguments of a vehicle class from a mapping (a TOML table), its keys checked.

    Parameters
    ----------
    data : dict
        Symbols -> values, an optional ``name``.
    required, optional : dict
        Symbol tables of the model's required and optional keys.
    source : str
        What the mapping came from (a file name), to start every message.
    default_name : str
        The name when ``data`` has none.
    model : str, optional
        The model in words for the message on an unknown key (e.g. ``"full car"``).

    Raises
    ------
    InputError
        Naming the first unknown or missing key (with its unit) or a name that is not a string.
    """
    unknown = [k for k in data if k not in required and k not in optional and k != "name"]
    if unknown:
        what = f" for a {model}" if model else ""
        raise InputError(f"{source}: unknown key {unknown[0]!r}{what} (expected "
                         f"{', '.join(required)}; optional {', '.join(optional)}; and 'name')")
    missing = [k for k in required if k not in data]
    if missing:
        desc, unit, _ = required[missing[0]]
        raise InputError(f"{source}: missing key {missing[0]!r} ({desc} [{unit}])")
    name = data.get("name", default_name)
    if not isinstance(name, str):
        raise InputError(f"{source}: key 'name' must be a string, got {name!r}")
    return {**data, "name": name}


def build_vehicle(cls, arguments, *, source):
    """``cls(**arguments)``, a parameter's error message prefixed with ``source``."""
    try:
        return cls(**arguments)
    except InputError as exc:
        raise InputError(f"{source}: {exc}") from None


def preset_of(presets, name, what):
    """``presets[name]``, or an InputError listing the known names (``what``: "vehicle")."""
    try:
        return presets[name]
    except (KeyError, TypeError):
        raise InputError(f"unknown {what} preset {name!r}; known presets: "
                         f"{', '.join(presets)}") from None


@dataclass(frozen=True)
class Vehicle:
    """Half-car parameters with the paper's symbols (Table 1).

    Attributes
    ----------
    A, B : float
        Distances from the centre of gravity to the front and rear axle [m].
    Ms1, Ms2 : float
        Front and rear shares of the sprung mass as listed in Table 1 [kg]. The model uses the
        total ``Ms = Ms1 + Ms2`` and splits the static load by the lever rule (Eq. 3).
    Mt1, Mt2 : float
        Front and rear unsprung masses [kg].
    J : float
        Body pitch moment of inertia about the CG [kg m^2].
    Ks1, Ks2 : float
        Suspension stiffnesses [N/m].
    Kt1, Kt2 : float
        Tyre radial stiffnesses [N/m].
    Cs1, Cs2 : float
        Suspension damping coefficients [N s/m].
    Ct1, Ct2 : float
        Tyre damping coefficients [N s/m].
    name : str
        Label.
    bump_clearance1, bump_clearance2 : float, optional
        Free suspension compression before the front / rear bump stop [m], from static
        equilibrium (SPEC-vehicles V3); absent: no bump stop.
    bump_stiffness1, bump_stiffness2 : float, optional
        Bump-stop stiffness [N/m], given with the clearance.
    rebound_clearance1, rebound_clearance2 : float, optional
        Free suspension extension before the rebound stop [m]; absent: no rebound stop.
    rebound_stiffness1, rebound_stiffness2 : float, optional
        Rebound-stop stiffness [N/m], given with the clearance.
    Cs_rebound1, Cs_rebound2 : float, optional
        Damping in extension [N s/m] (``Cs1``, ``Cs2`` act in compression); absent: equal to
        ``Cs``.
    h_cg : float, optional
        Height of the centre of gravity above the road [m] (SPEC-vehicles V4): a driver's
        acceleration ``a`` puts the pitch moment ``Ms a h_cg`` on the body; absent: none.
    """

    A: float
    B: float
    Ms1: float
    Ms2: float
    Mt1: float
    Mt2: float
    J: float
    Ks1: float
    Ks2: float
    Kt1: float
    Kt2: float
    Cs1: float
    Cs2: float
    Ct1: float
    Ct2: float
    name: str = "vehicle"
    bump_clearance1: float | None = None
    bump_stiffness1: float | None = None
    rebound_clearance1: float | None = None
    rebound_stiffness1: float | None = None
    Cs_rebound1: float | None = None
    bump_clearance2: float | None = None
    bump_stiffness2: float | None = None
    rebound_clearance2: float | None = None
    rebound_stiffness2: float | None = None
    Cs_rebound2: float | None = None
    h_cg: float | None = None

    def __post_init__(self):
        check_parameters(self, SYMBOLS)
        check_parameters(self, OPTIONAL, skip_absent=True)
        given = (lambda v: v is not None)            # an absent stop: None
        check_stops(self, "12", has_clearance=given, has_stiffness=given)

    # ------------------------------------------------------------------ derived quantities
    @property
    def wheelbase(self) -> float:
        """Wheelbase ``L = A + B`` [m]."""
        return self.A + self.B

    @property
    def sprung_mass(self) -> float:
        """Total sprung mass ``Ms = Ms1 + Ms2`` [kg]."""
        return self.Ms1 + self.Ms2

    @property
    def static_loads(self) -> tuple[float, float]:
        """Static axle loads ``(Fst1, Fst2)`` [N] by the lever rule (paper Eq. 3)."""
        L, Ms = self.wheelbase, self.sprung_mass
        return (Ms * GRAVITY * self.B / L + self.Mt1 * GRAVITY,   # paper Eq. 3
                Ms * GRAVITY * self.A / L + self.Mt2 * GRAVITY)

    def mass_matrix(self) -> np.ndarray:
        """Mass matrix ``M = diag(Ms, J, Mt1, Mt2)`` [kg, kg m^2], shape (4, 4)."""
        return np.diag([self.sprung_mass, self.J, self.Mt1, self.Mt2])

    def _spring_matrix(self, k1, k2, kt1, kt2) -> np.ndarray:
        A, B = self.A, self.B
        return np.array([
            [k1 + k2, A * k1 - B * k2, -k1, -k2],
            [A * k1 - B * k2, A * A * k1 + B * B * k2, -A * k1, B * k2],
            [-k1, -A * k1, k1 + kt1, 0.0],
            [-k2, B * k2, 0.0, k2 + kt2],
        ])

    def stiffness_matrix(self, contact=(True, True)) -> np.ndarray:
        """Stiffness matrix ``K`` [N/m, N, N m] of paper Eq. 1, shape (4, 4).

        Parameters
        ----------
        contact : (bool, bool)
            Whether the front and rear tyre touch the road; an airborne tyre adds no stiffness.
        """
        return self._spring_matrix(self.Ks1, self.Ks2, self.Kt1 * bool(contact[0]),
                                   self.Kt2 * bool(contact[1]))

    def damping_matrix(self, contact=(True, True)) -> np.ndarray:
        """Damping matrix ``C`` [N s/m, N s, N m s] of paper Eq. 1, shape (4, 4)."""
        return self._spring_matrix(self.Cs1, self.Cs2, self.Ct1 * bool(contact[0]),
                                   self.Ct2 * bool(contact[1]))

    def system(self):
        """The half car as the kernels integrate it (:class:`bumpsim.system.MechanicalSystem`).

        Coordinates ``heave, pitch, wheel_front, wheel_rear``; tyres ``front`` (offset 0) and
        ``rear`` (offset ``L``); ``M``, ``K``, ``C`` of the body and suspension (tyres
        excluded), paper Eq. 1.
        """
        from .system import MechanicalSystem, PointTyre
        F1, F2 = self.static_loads
        tyres = (PointTyre("front", 2, self.Kt1, self.Ct1, F1, 0.0),
                 PointTyre("rear", 3, self.Kt2, self.Ct2, F2, self.wheelbase))
        b = np.zeros(4)
        b[1] = self.sprung_mass * (self.h_cg or 0.0)     # SPEC-vehicles V4: +Ms a h_cg on pitch
        return MechanicalSystem(
            mass=self.mass_matrix(), stiffness=self._spring_matrix(self.Ks1, self.Ks2, 0.0, 0.0),
            damping=self._spring_matrix(self.Cs1, self.Cs2, 0.0, 0.0), tyres=tyres,
            elements=self.elements(), coordinates=("heave", "pitch", "wheel_front",
                                                   "wheel_rear"),
            load_transfer=b)

    def elements(self) -> tuple:
        """The switching suspension elements (bump and rebound stops, asymmetric dampers) of
        the front and the rear suspension (SPEC-vehicles V3); only those that can switch.

        The deflections (compression positive) are ``s1 = z1 - (z + A theta)`` and
        ``s2 = z2 - (z - B theta)``.
        """
        import math
        from .system import SuspensionElement
        out = []
        rows = {"1": (-1.0, -self.A, 1.0, 0.0), "2": (-1.0, self.B, 0.0, 1.0)}
        for n, name in (("1", "front"), ("2", "rear")):
            cs = getattr(self, f"Cs{n}")
            cr = getattr(self, f"Cs_rebound{n}")

            def opt(key, absent):
                v = getattr(self, f"{key}{n}")
                return absent if v is None else v
            el = SuspensionElement(
                name=name, g=rows[n], damping=cs, damping_rebound=cs if cr is None else cr,
                bump_clearance=opt("bump_clearance", math.inf),
                bump_stiffness=opt("bump_stiffness", 0.0),
                rebound_clearance=opt("rebound_clearance", math.inf),
                rebound_stiffness=opt("rebound_stiffness", 0.0))
            if el.is_active:
                out.append(el)
        return tuple(out)

    def natural_frequencies(self) -> np.ndarray:
        """Undamped natural frequencies [Hz] with both tyres in contact, ascending, shape (4,)."""
        from scipy.linalg import eigh
        w2 = eigh(self.stiffness_matrix(), self.mass_matrix(), eigvals_only=True)
        return np.sqrt(w2) / (2 * np.pi)

    # ------------------------------------------------------------------ conversions
    def to_dict(self) -> dict:
        """Table-1 symbols -> values (plus ``name`` and the optional keys that are set)."""
        d = {f.name: getattr(self, f.name) for f in fields(self)
             if f.name not in OPTIONAL or getattr(self, f.name) is not None}
        return d

    @classmethod
    def from_dict(cls, data: dict, *, source: str = "vehicle") -> "Vehicle":
        """Build a vehicle from a mapping of Table-1 symbols (plus optional ``name``).

        Raises
        ------
        InputError
            Naming the first missing, unknown or bad key.
        """
        return build_vehicle(cls, vehicle_arguments(data, SYMBOLS, OPTIONAL, source=source,
                                                    default_name="vehicle"), source=source)

    def describe(self) -> str:
        """A Table-1 style listing: symbol, descriptive name, value, unit."""
        lines = [f"{self.name}"]
        for sym, (desc, unit, _) in SYMBOLS.items():
            lines.append(f"  {sym:4s} {desc:28s} {getattr(self, sym):>14.6g} {unit}")
        for sym, (desc, unit, _) in OPTIONAL.items():
            if getattr(self, sym) is not None:
                lines.append(f"  {sym} ({desc}) {getattr(self, sym):.6g} {unit}")
        return "\n".join(lines)

    # descriptive aliases (read-only), so the public API reads in words
    cg_to_front_axle = property(lambda self: self.A, doc="``A`` [m]")
    cg_to_rear_axle = property(lambda self: self.B, doc="``B`` [m]")
    unsprung_mass_front = property(lambda self: self.Mt1, doc="``Mt1`` [kg]")
    unsprung_mass_rear = property(lambda self: self.Mt2, doc="``Mt2`` [kg]")
    pitch_inertia = property(lambda self: self.J, doc="``J`` [kg m^2]")
    tyre_stiffness_front = property(lambda self: self.Kt1, doc="``Kt1`` [N/m]")
    tyre_stiffness_rear = property(lambda self: self.Kt2, doc="``Kt2`` [N/m]")


# paper Table 1
PRESETS = {
    "passenger-car": Vehicle(
        A=1.80, B=1.01, Ms1=322.41, Ms2=574.59, Mt1=43.76, Mt2=70.53, J=1630.75,
        Ks1=66793.0, Ks2=18608.0, Kt1=201021.0, Kt2=201021.0, Cs1=1189.0, Cs2=998.0,
        Ct1=14.6, Ct2=14.6, name="passenger-car"),
    "heavy-truck": Vehicle(
        A=3.78, B=2.31, Ms1=2446.59, Ms2=4014.10, Mt1=272.03, Mt2=521.39, J=46438.80,
        Ks1=198311.31, Ks2=1138713.36, Kt1=788340.02, Kt2=875933.02, Cs1=2627.80, Cs2=2627.80,
        Ct1=14.6, Ct2=14.6, name="heavy-truck"),
}


def vehicle_preset(name: str) -> Vehicle:
    """The paper's vehicles by name: ``"passenger-car"`` or ``"heavy-truck"`` (Table 1).

    Raises
    ------
    InputError
        For an unknown name, listing the known ones.
    """
    return preset_of(PRESETS, name, "vehicle")
