"""The gear train as data: bodies and the elements that connect them.

Frames and coordinates (written once, used by every solver)
-----------------------------------------------------------
* Plane: (H, V) = (global Z, global Y); global X is axial.  Positive rotation
  is from H towards V (counter-clockwise seen from +X... i.e. about −X; only the
  in-plane sense matters here).  Gravity acts along −V.
* ``frame = "carrier"``: coordinates in the frame rotating with the
  differential carrier H at constant speed Ω (the paper's H_I, V_I).  The
  differential stage (s1, p_i, r1) and the carrier itself live here, so their
  lines of action are constant.  Inertia in this frame gives the gyroscopic
  matrix G and centripetal stiffness Kω: ``M(q̈ + 2ΩJq̇ − Ω²q)`` per body,
  J = [[0, −1], [1, 0]] (``system.J2``), i.e. G = 2m·J on (H, V), Kω = m·I.
* ``frame = "fixed"``: inertial coordinates (the encased stage, g/f members
  and the case; the paper's H_II, V_II).
* Every body has up to five DOFs: ``x`` — torsional line displacement
  ``x = r_ref·θ`` (θ the small rotation relative to the body's nominal
  rotation, positive counter-clockwise, so planet and ring signs differ from the
  paper's Eq. 10 where they are taken in the direction of their rotation),
  ``H``, ``V`` — translations of its reference point along the body's DOF axes,
  which are the stage axes rotated by ``axis_angle`` (for planets
  ``axis_angle = ψ_i``, so ``H`` is radial and ``V`` tangential: the paper's
  H_pi, V_pi), and, for a body held at two axial stations (the carrier),
  ``rH``, ``rV`` — small tilts [rad] about its H and V axes.
* Axial stations: global X, the input end of the case at 0.  A body's reference
  point sits on the axis at ``station``; its plane (gears, planet pins) there.
* Displacement of a material point ``p`` (stage frame) at axial station ``x``:
  ``R(axis_angle)·([H, V] + (x − station)·J·[rH, rV]) + (x/r_ref)·ẑ×(p − c)``
  with J = [[0, −1], [1, 0]] (a tilt about H lifts points on the output side:
  ``X̂ × ...``; see :func:`mbs.model.system.Assembler.point_rows`).  Every coupling
  vector is built from this one rule.
* Elements that sit in the case (encased pins, floating-member supports, carrier
  journals) reference the case's motion at their own point (:mod:`mbs.model.coupling`);
  ``"ground"`` is the foundation only.
* The carrier's journal bearings (input/output) and any other fixed-frame element
  on a carrier-frame body cross the frames.  Written consistently their law in
  carrier coordinates is periodic in the carrier angle (harmonics fH, 2fH:
  :class:`mbs.model.coupling.Coupling`); the paper's Eq. 5 uses K directly between the
  carrier-frame carrier and the fixed-frame case (``coupling.carrier_bearing_coupling
  = "paper"``, an option that fails the rigid-body checks of ``gearbox check``).
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .gears import MeshStiffness


@dataclass(frozen=True)
class Body:
    """A rigid member.

    Attributes
    ----------
    name : str
    frame : {"carrier", "fixed"}
    mass : float            translational mass [kg] (0: no H, V DOFs)
    inertia : float         polar moment of inertia [kg·m²] (0: no x DOF)
    r_ref : float           radius of the torsional line displacement x = r_ref·θ [m]
    center : (2,) array     nominal centre in the stage frame [m]
    axis_angle : float      angle of the DOF axes [rad]
    speed : float           nominal rotation speed relative to its frame [rad/s]
    eccentricity : float    run-out eccentricity [m]
    eccentricity_phase : float  phase of the eccentricity at t = 0 [rad]
    station : float         axial position (global X) of the reference point and the body's plane [m]
    tilt : bool             tilt DOFs ``rH``, ``rV`` [rad] (a member supported at two axial stations)
    inertia_transverse : float  I_d about a transverse axis through the reference point [kg·m²]
    carried_mass : float    mass [kg] of members whose weight it carries but not their inertia (floating
                            members under ``floating.carried = "weight"``): gravity acts on mass + carried_mass
    """

    name: str
    frame: str
    mass: float
    inertia: float
    r_ref: float
    center: np.ndarray = field(default_factory=lambda: np.zeros(2))
    axis_angle: float = 0.0
    speed: float = 0.0
    eccentricity: float = 0.0
    eccentricity_phase: float = 0.0
    torsion: bool = True
    translation: bool = True
    station: float = 0.0    # axial position X of its reference point (and plane) [m]
    tilt: bool = False      # tilt DOFs rH, rV about its H and V axes (members held at two stations)
    inertia_transverse: float = 0.0   # I_d about a transverse axis through the reference point [kg·m²]
    carried_mass: float = 0.0         # weight only, see the class docstring [kg]

    @property
    def dofs(self) -> tuple[str, ...]:
        return ((("x",) if self.torsion else ()) + (("H", "V") if self.translation else ())
                + (("rH", "rV") if self.tilt else ()))

    @property
    def weight_mass(self) -> float:
        """The mass [kg] gravity acts on at this body: its own and what it carries."""
        return self.mass + self.carried_mass

    @property
    def m_eq(self) -> float:
        """Equivalent torsional mass I / r_ref² [kg]."""
        return self.inertia / self.r_ref ** 2


@dataclass(frozen=True)
class GearMesh:
    """A gear mesh: body ``a`` pushes body ``b`` along the unit line of action ``n``.

    The deflection (compression positive) is δ = n·(u_a(p) − u_b(p)) + ε(t),
    with ``p`` any point of the line of action; ε is the equivalent mesh error
    (the paper's −e) given as lines ``error_lines = [(f_Hz, complex amplitude)]``,
    ε(t) = Re Σ a·e^{i2πft}.  Stiffness k(t) = k_mean·l(f_mesh·t − phase).
    """

    name: str
    stage: str
    kind: str
    a: str
    b: str
    point: np.ndarray
    direction: np.ndarray
    stiffness: MeshStiffness
    damping: float
    frequency: float
    phase: float
    error_lines: tuple = ()
    planet: int = 0
    lever_arms: tuple | None = None   # (arm_a, arm_b) [m]: literature convention, see mbs.model.lumped


@dataclass(frozen=True)
class Bearing:
    """A linear journal bearing: ``journal`` body inside ``housing`` at ``point``, axial ``station``.

    ``housing`` is a body name, ``"case:<master>"`` for a bore of the case
    superelement, or ``None`` for the foundation (ground).  ``K``, ``C`` are 2×2 in the
    bearing's frame (the stage frame of ``frame``); the force on the journal is
    ``−K(u − offset) − C u̇`` with u the journal displacement relative to the
    housing point.  ``offset`` is a position error of the housing point (m).
    ``station`` (None: the journal body's) is where the film sits; a case bore's motion is
    carried there from its master rigidly (``transport``, the rigid-pin rule) or, with
    ``transport=False``, taken as the master's translation (the paper's X_mj^g).
    """

    name: str
    journal: str
    housing: str | None
    point: np.ndarray
    K: np.ndarray
    C: np.ndarray
    frame: str
    offset: np.ndarray = field(default_factory=lambda: np.zeros(2))
    report: bool = True
    info: dict = field(default_factory=dict)
    station: float | None = None
    transport: bool = True


@dataclass(frozen=True)
class TorsionSpring:
    """Torsional spring between bodies ``a`` and ``b`` (``b`` None: ground): k·(θ_a − θ_b) [N·m/rad]."""

    name: str
    a: str
    b: str | None
    k: float
    c: float = 0.0


@dataclass(frozen=True)
class Support:
    """Isotropic translational spring [N/m] and damper [N·s/m] of a body's centre.

    ``reference``: ``"case"`` — the case's motion at the body's centre, the mean of the rigid
    transports of the case ``masters`` to that point (a rigid case: fixed in a solve, moving with the
    gearbox in the rigid-body checks); ``"ground"`` — the foundation (the paper's Eqs. 19/21 as
    written).  ``frame``: the frame the spring sits in (None: the body's own; a support in the case is
    ``"fixed"``).
    """

    name: str
    body: str
    k: float
    c: float = 0.0
    reference: str = "case"
    masters: tuple = ()
    frame: str | None = None


@dataclass(frozen=True)
class Load:
    """Constant torque on a body [N·m] (positive counter-clockwise)."""

    body: str
    torque: float


@dataclass
class GearTrain:
    """Everything derived from a config that the linear system needs; nothing assembled yet."""

    bodies: list[Body]
    meshes: list[GearMesh]
    bearings: list[Bearing]
    torsion_springs: list[TorsionSpring]
    supports: list[Support]
    loads: list[Load]
    carrier_speed: float
    gravity: float
    case: object | None = None
    centrifugal: bool = True
    frequencies_Hz: dict = field(default_factory=dict)
    stages: dict = field(default_factory=dict)
    derivations: list = field(default_factory=list)
    frame_coupling: str = "exact"   # law of fixed-frame elements on carrier-frame bodies: "exact" | "paper" (Eq. 5)
    drive_line: tuple = ()          # torsion springs to machines outside the gearbox (the load shaft)
    case_points: dict = field(default_factory=dict)   # master name -> global XYZ [m] (rigid case: geometry rule)

    def body(self, name: str) -> Body:
        for b in self.bodies:
            if b.name == name:
                return b
        raise KeyError(name)
