"""The vehicle specification: typed, frozen, in the project frame (see :mod:`bunker.conventions`).

Everything here is derived once from ``params/vehicle/*.yaml`` (authors' frame, verbatim numbers).
Frames: chassis C with x forward, y left, z up, origin at the left track attachment point A_left.
Track-plane points are ``(x, z)`` pairs (forward, up) relative to the side's attachment point; the
left track plane is at ``y = 0``, the right one at ``y = -track_gauge``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from bunker.spec._reader import Section, SpecError

SIDES = ("left", "right")
ROLLER_NAMES = (
    "sprocket",
    "idler_1",
    "idler_2",
    "upper_wheel",
    "road_wheel_1",
    "road_wheel_2",
    "road_wheel_3",
    "road_wheel_4",
)
LINK_NAMES = ("sprocket_arm", "idler_bracket", "front_arm", "rear_arm", "front_cart", "rear_cart")


def _xz(p: tuple[float, float]) -> np.ndarray:
    """Authors' track-plane point (x forward, y up) -> project (x, z)."""
    return np.array([p[0], p[1]], dtype=float)


def _diag_from_authors(ixx: float, iyy: float, izz: float) -> np.ndarray:
    """Principal inertias about authors' (x, y up, z right) -> project (x, y left, z up) diagonal."""
    return np.diag([ixx, izz, iyy])


@dataclass(frozen=True)
class ChassisSpec:
    """Chassis rigid body.

    Attributes:
        mass: [kg].
        com: centre of mass in C [m].
        inertia: inertia tensor about the CoM, axes parallel to C [kg m^2] (3x3).
        track_gauge: lateral distance of the two track planes [m].
        reference_point: RP (IMU / Vicon point) in C [m].
    """

    mass: float
    com: np.ndarray
    inertia: np.ndarray
    track_gauge: float
    reference_point: np.ndarray


@dataclass(frozen=True)
class RollerSpec:
    """A rolling body (sprocket, idlers, upper wheel, road wheels), a solid cylinder about y.

    Attributes:
        name: one of ROLLER_NAMES.
        center: centre in the track plane (x, z) relative to A [m].
        radius: contact radius R [m] (= diameter / 2).
        length: cylinder length along the axle [m].
        mass: [kg].
        inertia: principal inertias about (x, y = spin axis, z) at the centre [kg m^2] (3,).
        contact: contact type name (key of VehicleSpec.roller_contact_types).
    """

    name: str
    center: np.ndarray
    radius: float
    length: float
    mass: float
    inertia: np.ndarray
    contact: str


@dataclass(frozen=True)
class RollerContactType:
    """Roller-track contact constants of one roller type (docs/model.md §7.5).

    Attributes:
        Kn, Dn: normal stiffness [N/m] and damping [N s/m].
        Kl, Dl: lateral stiffness [N/m] and damping [N s/m].
        Krx, Drx, Kry, Dry: alignment stiffness [N m/rad] and damping [N m s/rad].
        viscous: True for the sprocket's no-slip viscous tangential law, False for Stribeck friction.
        Dt: viscous tangential damping [N s/m] (sprocket only, else 0).
    """

    Kn: float
    Dn: float
    Kl: float
    Dl: float
    Krx: float
    Drx: float
    Kry: float
    Dry: float
    viscous: bool
    Dt: float


@dataclass(frozen=True)
class SpringSpec:
    """Line spring-damper between two bodies (docs/model.md §4.4), f = c (s - s0) + d ds/dt, tension positive.

    Attributes:
        name: spring name.
        body_a, body_b: "chassis" or a link name.
        point_a, point_b: attachment points (x, z) relative to A at the initial configuration [m].
        stiffness: [N/m]; damping: [N s/m]; rest_length: [m].
    """

    name: str
    body_a: str
    point_a: np.ndarray
    body_b: str
    point_b: np.ndarray
    stiffness: float
    damping: float
    rest_length: float


@dataclass(frozen=True)
class SuspensionSpec:
    """Key points (x, z) relative to A [m], springs, cart stops and the massless-link decision.

    Attributes:
        points: name -> (x, z) for sprocket_arm_pivot, idler_bracket_pivot, bogie_pivot,
            front_cart_pivot, rear_cart_pivot.
        springs: the three springs per side.
        stop_limit: cart stop half-angle [rad]; stop_stiffness [N m/rad]; stop_damping [N m s/rad].
        link_mass: mass given to each massless link [kg]; link_inertia: its principal inertia [kg m^2].
    """

    points: dict[str, np.ndarray]
    springs: tuple[SpringSpec, ...]
    stop_limit: float
    stop_stiffness: float
    stop_damping: float
    link_mass: float
    link_inertia: float


@dataclass(frozen=True)
class DriveSpec:
    """Motor speed filter and compliant chain (docs/model.md §4.6).

    Attributes:
        filter_omega: first-order filter cut-off 2 pi f_crit [rad/s].
        chain_stiffness: [N m/rad]; chain_damping: [N m s/rad]; ratio: transmission ratio (1).
    """

    filter_omega: float
    chain_stiffness: float
    chain_damping: float
    ratio: float


@dataclass(frozen=True)
class TrackSpec:
    """Closed chain of N rigid elements with 6-DOF bushings and merged grouser pieces.

    Element frame E (project): x along the track (increasing index), y lateral (left), z inner normal.
    Origin at the element's x = 0 end ("frame_a"), mid-thickness, laterally centred.

    Attributes:
        n: number of elements per track.
        total_length: nominal track length [m]; element_length = total_length / n [m].
        thickness, width: element thickness (z_E) and width (y_E) [m].
        element_mass: mass of each element body incl. its grouser piece [kg] (n,).
        element_com: CoM in E [m] (n, 3).
        element_inertia: inertia about the CoM, axes || E [kg m^2] (n, 3, 3).
        bushing_stiffness, bushing_damping: diagonal 6-vectors in the authors' element frame order
            (axial, normal, lateral, torsion, about normal, in-plane bending)
            [N/m, N m/rad; N s/m, N m s/rad].
        layout_xz: initial frame_a positions (x, z) relative to A [m] (n, 2).
        layout_pitch: initial element angle about +y_C [rad] (n,) (= -thZ of the authors).
        grouser_*: per element arrays (docs/model.md §6.5): has, cm1, cm2, lg [m], fr, fl.
        grouser_height: [m]; grouser_mass: per full grouser [kg].
        roller_frame_N: roller-contact point in E [m]; ground_frame_S: ground-contact frame origin in E [m].
    """

    n: int
    total_length: float
    element_length: float
    thickness: float
    width: float
    element_mass: np.ndarray
    element_com: np.ndarray
    element_inertia: np.ndarray
    bushing_stiffness: np.ndarray
    bushing_damping: np.ndarray
    layout_xz: np.ndarray
    layout_pitch: np.ndarray
    grouser_has: np.ndarray
    grouser_cm1: np.ndarray
    grouser_cm2: np.ndarray
    grouser_lg: np.ndarray
    grouser_fr: np.ndarray
    grouser_fl: np.ndarray
    grouser_height: float
    grouser_mass: float
    roller_frame_N: np.ndarray
    ground_frame_S: np.ndarray


@dataclass(frozen=True)
class FrictionCurve:
    """Stribeck curve mu(v) = g1 [tanh(g2 v) - tanh(g3 v)] + g4 tanh(g5 v) + g6 v (docs/model.md §7.2)."""

    g1: float
    g2: float
    g3: float
    g4: float
    g5: float
    g6: float


@dataclass(frozen=True)
class TerrainContactSpec:
    """Track-terrain contact constants (docs/model.md §8) that belong to the vehicle (not the soil).

    Attributes:
        n_lateral: lateral patches per element (nz).
        E_rubber: [Pa]; rubber_damping: k_vr [Pa s/m]; rate_delay: delay of the rate estimate [s].
        shear_reset_rate: kappa_j [1/s]; direction_speed_floor, bulldozing_speed_ramp [m/s];
        step_sharpness: w of H(v) [s/m]; rigid_threshold: [m]; shear_scheme: 0 backward Euler, 1 trapezoidal.
        far_height: quick rejection: an element whose S origin is this far above the ground has no point
            in contact [m]; jacobian_velocity_chord: chord of the velocity columns of the terrain
            Jacobian [m/s].
    """

    n_lateral: int
    E_rubber: float
    rubber_damping: float
    rate_delay: float
    shear_reset_rate: float
    direction_speed_floor: float
    bulldozing_speed_ramp: float
    step_sharpness: float
    rigid_threshold: float
    shear_scheme: int
    far_height: float
    jacobian_velocity_chord: float


@dataclass(frozen=True)
class VehicleSpec:
    """The whole vehicle (both sides use the same geometry, mirrored by the lateral offset)."""

    variant: str
    description: str
    source: str
    chassis: ChassisSpec
    suspension: SuspensionSpec
    rollers: tuple[RollerSpec, ...]
    roller_contact_types: dict[str, RollerContactType]
    roller_window_kappa: float
    friction: FrictionCurve
    drive: DriveSpec
    track: TrackSpec
    terrain_contact: TerrainContactSpec
    links_mass_compensated: bool = field(default=True)

    def side_offset(self, side: str) -> float:
        """Lateral (project y) position of a side's track plane in C [m]."""
        if side not in SIDES:
            raise KeyError(f"unknown side {side!r}; valid: {', '.join(SIDES)}")
        return 0.0 if side == "left" else -self.chassis.track_gauge

    def mass_properties(self) -> tuple[float, np.ndarray]:
        """Total mass [kg] and centre of mass in C [m] of the vehicle in its initial configuration."""
        m = self.chassis.mass
        mc = self.chassis.mass * self.chassis.com
        tr = self.track
        for side in SIDES:
            off = self.side_offset(side)
            for r in self.rollers:
                p = np.array([r.center[0], off, r.center[1]])
                m += r.mass
                mc = mc + r.mass * p
            for pos in self.link_positions().values():
                p = np.array([pos[0], off, pos[1]])
                m += self.suspension.link_mass
                mc = mc + self.suspension.link_mass * p
            for i in range(tr.n):
                c, s = math.cos(tr.layout_pitch[i]), math.sin(tr.layout_pitch[i])
                R = np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])
                p0 = np.array([tr.layout_xz[i, 0], off, tr.layout_xz[i, 1]])
                m += tr.element_mass[i]
                mc = mc + tr.element_mass[i] * (p0 + R @ tr.element_com[i])
        return float(m), mc / m

    def link_positions(self) -> dict[str, np.ndarray]:
        """CoM (x, z) of each massless link's stand-in body relative to A [m]."""
        pts = self.suspension.points
        rc = {r.name: r.center for r in self.rollers}
        return {
            "sprocket_arm": 0.5 * (pts["sprocket_arm_pivot"] + rc["sprocket"]),
            "idler_bracket": (pts["idler_bracket_pivot"] + rc["idler_1"] + rc["idler_2"]) / 3.0,
            "front_arm": 0.5 * (pts["bogie_pivot"] + pts["front_cart_pivot"]),
            "rear_arm": 0.5 * (pts["bogie_pivot"] + pts["rear_cart_pivot"]),
            "front_cart": pts["front_cart_pivot"].copy(),
            "rear_cart": pts["rear_cart_pivot"].copy(),
        }


# ----------------------------------------------------------------------------------------------
# derivations


def grouser_layout(n: int, total_length: float, count: int, pitch: float, length: float) -> dict:
    """Per-element grouser arrays (docs/model.md §6.6, the authors' script_grouser).

    Args:
        n: elements per track; total_length: track length [m]; count: number of grousers;
        pitch: grouser pitch [m]; length: grouser length along the track [m].

    Returns:
        dict of arrays (n,): has, cm1, cm2, lg [m], fr, fl. cm1 = l_e/2 for elements without grouser.
    """
    le = total_length / n
    has = np.zeros(n, bool)
    fr = np.zeros(n, bool)
    fl = np.zeros(n, bool)
    cm1 = np.full(n, le / 2)
    cm2 = np.zeros(n)
    lg = np.zeros(n)

    def elem(s: float) -> int:
        e = math.ceil(round(n * s / total_length, 12))
        if e < 1:
            e = n
        elif e > n:
            e = 1
        return e - 1

    def local(s: float) -> float:
        return (s - total_length) % le

    for k in range(count):
        sk = pitch * k
        sm, sp = sk - length / 2, sk + length / 2
        em, ep = elem(sm), elem(sp)
        um, up = local(sm), local(sp)
        if em == ep:
            e = em
            if has[e]:
                raise SpecError(f"grouser layout: element {e + 1} would carry two grousers (pitch {pitch} m)")
            has[e] = fr[e] = fl[e] = True
            lg[e] = length
            cm2[e] = 0.5 * (um + up)
            cm1[e] = (um**2 / 2 + (le - up) * (le + up) / 2) / (um + le - up)
        else:
            if ep != (em + 1) % n:
                raise SpecError(
                    f"grouser layout: grouser {k + 1} spans more than two elements (length {length} m)"
                )
            for e in (em, ep):
                if has[e]:
                    raise SpecError(f"grouser layout: element {e + 1} would carry two grouser pieces")
            has[em] = has[ep] = True
            cm1[em], cm2[em], lg[em], fl[em] = um / 2, (um + le) / 2, le - um, True
            cm1[ep], cm2[ep], lg[ep], fr[ep] = (up + le) / 2, up / 2, up, True
    return {"has": has, "cm1": cm1, "cm2": cm2, "lg": lg, "fr": fr, "fl": fl}


def element_at_arc(n: int, total_length: float, s: float) -> int:
    """The element (0-based) of an n-element track whose span holds the arc length s.

    Element i spans [i l_e, (i + 1) l_e) along the loop from element 1's frame_a (docs/model.md §6.6),
    l_e = total_length / n; s is wrapped onto the loop.

    Args:
        n: elements per track; total_length: track length [m]; s: arc length [m].
    """
    le = total_length / n
    return int(math.floor(round((s % total_length) / le, 9))) % n


def equivalent_element(track: TrackSpec, element: int, n: int) -> int:
    """The element of an n-element copy of ``track`` that carries the same piece of the belt.

    The piece is the centre of ``element``'s grouser part (cm2, docs/model.md §6.5), or its middle when
    it carries none: the material point a sinkage sensor on that element follows. With the grousers laid
    at their physical pitch (:func:`grouser_layout`) the returned element carries part of the same
    grouser, so a signal such as ``sinkage_grouser13_*`` compares like with like across element counts.

    Args:
        track: the track the element belongs to; element: its index (0-based); n: the other element count.

    Raises:
        SpecError: ``element`` is not an element of ``track``.
    """
    if not 0 <= element < track.n:
        raise SpecError(
            f"element {element} is not an element of the {track.n}-element track (0 ... {track.n - 1})"
        )
    local = track.grouser_cm2[element] if track.grouser_has[element] else 0.5 * track.element_length
    return element_at_arc(n, track.total_length, element * track.element_length + local)


def resample_layout(xz: np.ndarray, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Initial layout of n elements resampled from a published closed layout (frame_a points).

    The closed polyline through the given frame_a points (x, z) is divided into n equal arcs, so the
    loop and its pre-stretch ratio are kept; each element points at the next frame_a point.

    Returns:
        (n, 2) frame_a positions and (n,) angles about +y_C [rad] (x_E = (cos, -sin) in (x, z)).
    """
    pts = np.vstack([xz, xz[:1]])
    seg = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    targets = np.arange(n + 1) * s[-1] / n
    out = np.stack([np.interp(targets, s, pts[:, 0]), np.interp(targets, s, pts[:, 1])], axis=1)
    d = np.diff(out, axis=0)
    pitch = np.arctan2(-d[:, 1], d[:, 0])  # rotation about +y: x_E = (cos p, -sin p) in (x, z)
    return out[:-1], pitch


def friction_curve(mu_s: float, mu_k: float, v_e1: float, v_e2: float, k_v: float) -> FrictionCurve:
    """Coefficients of the authors' Stribeck curve from (mu_s, mu_k, v_e1, v_e2, k_v) (docs/model.md §7.2)."""
    g4 = mu_k - k_v * v_e2
    g1 = (mu_s - math.tanh(2 * v_e1 / v_e2) * g4 - 2 * k_v * v_e1) / (
        math.tanh(2 * v_e2 / v_e1) - math.tanh(2 * v_e1 / v_e2)
    ) - g4
    return FrictionCurve(g1=g1, g2=2 / v_e1, g3=3 / v_e2, g4=g4, g5=2 / v_e1, g6=k_v)


def _box_inertia_authors(m: float, lx: float, ly: float, lz: float) -> tuple[float, float, float]:
    return m / 12 * (ly**2 + lz**2), m / 12 * (lx**2 + lz**2), m / 12 * (lx**2 + ly**2)


def build_vehicle(data: dict, source: str, layout: dict, layout_source: str) -> VehicleSpec:
    """Validate a (merged) vehicle mapping and derive the project-frame VehicleSpec.

    One parser per section of the file, in the file's order; each reads its keys, rejects unknown ones
    and returns its frozen spec. Errors name the file and the dotted key.

    Args:
        data: the vehicle mapping (the variant merged onto its ``base`` chain, overrides applied).
        source: the variant's file (named in errors).
        layout: the initial track layout mapping (``track.layout_file``); layout_source: its file.

    Raises:
        SpecError: a missing, unknown or out-of-range key, naming the file and the key.
    """
    top = Section(data, source)
    top.str("frame", choices=("authors_y_up",))
    variant = top.str("variant")
    description = top.str("description", "")
    top.raw("base", None)
    chassis = parse_chassis(top.section("chassis"))
    suspension, roller_centers = parse_suspension(top.section("suspension"))
    rollers = parse_rollers(top.section("rolling_bodies"), roller_centers)
    drive = parse_drive(top.section("drive"))
    track = parse_track(top.section("track"), layout, layout_source, suspension.points["sprocket_arm_pivot"])
    contact_types, window_kappa, friction = parse_roller_contact(top.section("roller_contact"))
    terrain_contact = parse_terrain_contact(top.section("terrain_contact"))
    top.done()
    proto = VehicleSpec(
        variant=variant,
        description=description,
        source=source,
        chassis=chassis,
        suspension=suspension,
        rollers=rollers,
        roller_contact_types=contact_types,
        roller_window_kappa=window_kappa,
        friction=friction,
        drive=drive,
        track=track,
        terrain_contact=terrain_contact,
    )
    return compensate_link_masses(proto)


def parse_chassis(c: Section) -> ChassisSpec:
    """``chassis``: mass, CoM, inertia, gauge and RP, converted from the authors' frame (docs/model.md §3).

    The mass and CoM are those of the file; :func:`compensate_link_masses` later takes the stand-in link
    masses out of them.
    """
    from bunker.conventions import from_authors

    mass = c.float("mass_kg", positive=True)
    com_a = np.array(c.vector("com_m", 3))
    inertia_a = c.vector("inertia_kgm2", 3)
    for i, v in enumerate(inertia_a):
        if v <= 0:
            raise SpecError(f"{c.source}: chassis.inertia_kgm2[{i}] must be > 0, got {v}")
    gauge = c.float("track_gauge_m", positive=True, max=2.0)
    rp_a = np.array(c.vector("reference_point_m", 3))
    c.done()
    return ChassisSpec(mass, from_authors(com_a), _diag_from_authors(*inertia_a), gauge, from_authors(rp_a))


SUSPENSION_POINTS = (
    "sprocket_arm_pivot",
    "sprocket_center",
    "idler_bracket_pivot",
    "idler_1_center",
    "idler_2_center",
    "upper_wheel_center",
    "bogie_pivot",
    "front_cart_pivot",
    "rear_cart_pivot",
    "road_wheel_1_center",
    "road_wheel_2_center",
    "road_wheel_3_center",
    "road_wheel_4_center",
)
"""Keys of the track-plane points under ``suspension`` (pivots, and ``<roller>_center`` per roller)."""


def parse_suspension(s: Section) -> tuple[SuspensionSpec, dict[str, np.ndarray]]:
    """``suspension``: key points, springs, cart stops, massless links (docs/model.md §4.1, §4.4, §4.5).

    Returns:
        (spec, roller centres): the roller centres (x, z) relative to A [m] by roller name, the
        ``<roller>_center`` points, which the rollers' spec holds (not the suspension's).
    """
    pts = {key: _xz(s.vector(key, 2)) for key in SUSPENSION_POINTS}
    sp = s.section("springs")
    springs = []
    bodies = ("chassis", *LINK_NAMES)
    for name in ("sprocket_arm", "bogie", "idler"):
        q = sp.section(name)
        springs.append(
            SpringSpec(
                name=name,
                body_a=q.str("body_a", choices=bodies),
                point_a=_xz(q.vector("point_a", 2)),
                body_b=q.str("body_b", choices=bodies),
                point_b=_xz(q.vector("point_b", 2)),
                stiffness=q.float("stiffness_N_m", min=0.0),
                damping=q.float("damping_Ns_m", min=0.0),
                rest_length=q.float("rest_length_m", positive=True),
            )
        )
        q.done()
    sp.done()
    st = s.section("cart_stops")
    stop_limit = st.float("limit_rad", min=0.0, max=math.pi / 2)
    stop_k = st.float("stiffness_Nm_rad", min=0.0)
    stop_d = st.float("damping_Nms_rad", min=0.0)
    st.done()
    ml = s.section("massless_links")
    link_mass = ml.float("mass_kg", positive=True, max=1.0)
    link_inertia = ml.float("inertia_kgm2", positive=True, max=1.0)
    ml.done()
    s.done()
    spec = SuspensionSpec(
        points={k: v for k, v in pts.items() if not k.endswith("_center")},
        springs=tuple(springs),
        stop_limit=stop_limit,
        stop_stiffness=stop_k,
        stop_damping=stop_d,
        link_mass=link_mass,
        link_inertia=link_inertia,
    )
    return spec, {k.removesuffix("_center"): v for k, v in pts.items() if k.endswith("_center")}


def parse_rollers(rb: Section, centers: dict[str, np.ndarray]) -> tuple[RollerSpec, ...]:
    """``rolling_bodies``: solid cylinders, m = rho pi (d/2)^2 L, in :data:`ROLLER_NAMES` order.

    docs/model.md §4.2.

    Args:
        rb: the section.
        centers: roller name -> centre (x, z) relative to A [m] (from :func:`parse_suspension`).
    """
    inertia_conv = rb.str("inertia_convention", choices=("msl_quirk", "geometric"))
    rollers = []
    for name in ROLLER_NAMES:
        q = rb.section(name)
        d = q.float("diameter_m", positive=True, max=1.0)
        L = q.float("length_m", positive=True, max=1.0)
        rho = q.float("density_kg_m3", positive=True, max=30000.0)
        contact = q.str("contact", choices=("sprocket", "idler", "road_wheel"))
        q.done()
        r = d / 2
        m = rho * math.pi * r**2 * L
        polar = m * r**2 / 2
        transverse = m * (L**2 + 3 * r**2) / 12
        # project axes: (x, y = spin axis, z)
        if inertia_conv == "msl_quirk":
            inertia = np.array([polar, transverse, transverse])
        else:
            inertia = np.array([transverse, polar, transverse])
        rollers.append(
            RollerSpec(
                name=name, center=centers[name], radius=r, length=L, mass=m, inertia=inertia, contact=contact
            )
        )
    rb.done()
    return tuple(rollers)


def parse_drive(dr: Section) -> DriveSpec:
    """``drive``: motor speed filter and chain (docs/model.md §4.6); only the chain ratio 1 is supported."""
    drive = DriveSpec(
        filter_omega=2 * math.pi * dr.float("filter_cutoff_Hz", positive=True, max=1e4),
        chain_stiffness=dr.float("chain_stiffness_Nm_rad", positive=True),
        chain_damping=dr.float("chain_damping_Nms_rad", min=0.0),
        ratio=dr.float("chain_ratio", positive=True),
    )
    if drive.ratio != 1.0:
        raise SpecError(
            f"{dr.source}: drive.chain_ratio = {drive.ratio} is not supported "
            "(only 1.0, as in docs/model.md §4.6)"
        )
    dr.done()
    return drive


def bushing_constants(
    element_length: float,
    thickness: float,
    width: float,
    E: float,
    poisson: float,
    stiffening: float,
    damping_ratio: float,
    damping_ratio_bending: float,
) -> tuple[np.ndarray, np.ndarray]:
    """Diagonal stiffness and damping of the bushing between two elements (docs/model.md §6.3).

    A rubber beam of length l_e and cross-section h x b: axial k E A / l_e, shear k G A / l_e (twice),
    torsion k G h b^3 / (12 l_e), out-of-plane bending k E h b^3 / (12 l_e), in-plane bending (not
    stiffened) E b h^3 / (12 l_e), with G = E / (2 (1 + nu)), A = h b; damping D = zeta K (zeta_b for the
    in-plane bending).

    Args:
        element_length: l_e [m]; thickness: h [m]; width: b [m]; E: rubber modulus [Pa]; poisson: nu [-];
        stiffening: k [-]; damping_ratio: zeta [s]; damping_ratio_bending: zeta_b [s].

    Returns:
        (K, D) 6-vectors in the authors' element frame order (axial x, normal y, lateral z, torsion,
        about normal, in-plane bending) [N/m, N m/rad; N s/m, N m s/rad].
    """
    le, thick, kfac = element_length, thickness, stiffening
    G = E / (2 * (1 + poisson))
    A = thick * width
    K = np.array(
        [
            kfac * E * A / le,
            kfac * G * A / le,
            kfac * G * A / le,
            kfac * G * thick * width**3 / (12 * le),
            kfac * E * thick * width**3 / (12 * le),
            E * width * thick**3 / (12 * le),
        ]
    )
    zeta = damping_ratio
    D = K * np.array([zeta, zeta, zeta, zeta, zeta, damping_ratio_bending])
    return K, D


def element_bodies(
    n: int,
    element_length: float,
    thickness: float,
    width: float,
    track_mass: float,
    inertia_mass: float,
    grousers: dict,
    grouser_length: float,
    grouser_height: float,
    grouser_mass: float,
    split: str,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Mass, CoM in E and inertia of every element body with its merged grouser piece.

    docs/model.md §6.1-§6.2.

    Args:
        n: elements; element_length, thickness, width: [m]; track_mass: whole track [kg] (element mass =
        track_mass / n); inertia_mass: the mass the box inertia of a bare element is computed with [kg]
        (the whole track's for ``whole_track_mass``, as implemented by the authors); grousers: the arrays
        of :func:`grouser_layout`; grouser_length, grouser_height: [m]; grouser_mass: per full grouser
        [kg]; split: ``full_per_piece`` (each piece of a split grouser has the full mass) or ``by_length``.

    Returns:
        masses (n,) [kg], CoMs in E (n, 3) [m], inertias about the CoM, axes || E (n, 3, 3) [kg m^2].
    """
    le, thick = element_length, thickness
    me = track_mass / n
    el_I_a = _box_inertia_authors(inertia_mass, le, thick, width)  # authors: x along, y thickness, z width
    el_I = _diag_from_authors(*el_I_a)
    el_com = np.array([le / 2, 0.0, 0.0])
    masses = np.zeros(n)
    coms = np.zeros((n, 3))
    inertias = np.zeros((n, 3, 3))
    for i in range(n):
        mi, ci, Ii = me, el_com.copy(), el_I.copy()
        if grousers["has"][i]:
            lg = grousers["lg"][i]
            mg = grouser_mass if split == "full_per_piece" else grouser_mass * lg / grouser_length
            cg = np.array([grousers["cm2"][i], 0.0, -thick / 2 - grouser_height / 2])
            Ig = _diag_from_authors(*_box_inertia_authors(mg, lg, grouser_height, width))
            mt = mi + mg
            ct = (mi * ci + mg * cg) / mt
            It = np.zeros((3, 3))
            for mm, cc, II in ((mi, ci, Ii), (mg, cg, Ig)):
                dvec = cc - ct
                It += II + mm * (dvec @ dvec * np.eye(3) - np.outer(dvec, dvec))
            mi, ci, Ii = mt, ct, It
        masses[i], coms[i], inertias[i] = mi, ci, Ii
    return masses, coms, inertias


def parse_layout(
    layout: dict, layout_source: str, pivot: np.ndarray, n: int
) -> tuple[np.ndarray, np.ndarray]:
    """The initial track layout file (docs/model.md §6.4): frame_a points relative to A and element angles.

    Args:
        layout: the layout mapping; layout_source: its file (named in errors).
        pivot: the sprocket-arm pivot (x, z) relative to A [m], the origin of the published points.
        n: elements per track; a layout with another count is resampled (:func:`resample_layout`).

    Returns:
        (n, 2) frame_a positions (x, z) relative to A [m] and (n,) angles about +y_C [rad].
    """
    lay = Section(layout, layout_source)
    lay.str("frame", choices=("authors_y_up",))
    sx = np.array(lay.array("startX_P0_m"))
    sy = np.array(lay.array("startY_P0_m", len(sx)))
    thz = np.array(lay.array("thZ_rad", len(sx)))
    lay.done()
    layout_xz = np.stack([pivot[0] + sx, pivot[1] + sy], axis=1)
    layout_pitch = -thz
    if n != len(sx):
        layout_xz, layout_pitch = resample_layout(layout_xz, n)
    return layout_xz, layout_pitch


def parse_track(t: Section, layout: dict, layout_source: str, pivot: np.ndarray) -> TrackSpec:
    """``track``: elements, bushing, grousers and the initial layout (docs/model.md §6).

    Args:
        t: the section; layout, layout_source: the layout file's mapping and path (``track.layout_file``).
        pivot: the sprocket-arm pivot (x, z) relative to A [m] (origin of the layout's points).
    """
    from bunker.conventions import from_authors

    n = t.int("n_elements", min=8, max=400)
    total_length = t.float("total_length_m", positive=True, max=10.0)
    thick = t.float("thickness_m", positive=True, max=0.1)
    width = t.float("width_m", positive=True, max=1.0)
    track_mass = t.float("mass_kg", positive=True)
    el_inertia_conv = t.str("inertia_convention", choices=("whole_track_mass", "geometric"))
    t.str("layout_file")
    b = t.section("bushing")
    kfac = b.float("stiffening_factor", positive=True)
    E = b.float("E_rubber_Pa", positive=True)
    nu = b.float("poisson_rubber", min=0.0, max=0.5)
    zeta = b.float("damping_ratio", min=0.0)
    zeta_b = b.float("damping_ratio_bending", min=0.0)
    b.done()
    g = t.section("grousers")
    g_count = g.int("count", min=0, max=1000)
    g_pitch = g.float("pitch_m", positive=True)
    g_len = g.float("length_m", positive=True)
    g_h = g.float("height_m", positive=True, max=0.1)
    g_mass = g.float("mass_kg", min=0.0)
    split = g.str("split_mass", choices=("full_per_piece", "by_length"))
    g.done()
    t.done()
    le = total_length / n
    if g_len >= le and g_count:
        raise SpecError(
            f"{t.source}: track.grousers.length_m = {g_len} must be shorter than an element ({le:.6f} m)"
        )
    if g_count * g_pitch > total_length + 1e-9:
        raise SpecError(
            f"{t.source}: {g_count} grousers at pitch {g_pitch} m do not fit on a {total_length} m track"
        )
    gl = grouser_layout(n, total_length, g_count, g_pitch, g_len)
    K, D = bushing_constants(le, thick, width, E, nu, kfac, zeta, zeta_b)
    masses, coms, inertias = element_bodies(
        n,
        le,
        thick,
        width,
        track_mass,
        track_mass if el_inertia_conv == "whole_track_mass" else track_mass / n,
        gl,
        g_len,
        g_h,
        g_mass,
        split,
    )
    layout_xz, layout_pitch = parse_layout(layout, layout_source, pivot, n)
    return TrackSpec(
        n=n,
        total_length=total_length,
        element_length=le,
        thickness=thick,
        width=width,
        element_mass=masses,
        element_com=coms,
        element_inertia=inertias,
        bushing_stiffness=K,
        bushing_damping=D,
        layout_xz=layout_xz,
        layout_pitch=layout_pitch,
        grouser_has=gl["has"],
        grouser_cm1=gl["cm1"],
        grouser_cm2=gl["cm2"],
        grouser_lg=gl["lg"],
        grouser_fr=gl["fr"],
        grouser_fl=gl["fl"],
        grouser_height=g_h,
        grouser_mass=g_mass,
        roller_frame_N=from_authors([le / 2, thick / 2, 0.0]),
        ground_frame_S=from_authors([0.0, -thick / 2, -width / 2]),
    )


def parse_roller_contact(rc: Section) -> tuple[dict[str, RollerContactType], float, FrictionCurve]:
    """``roller_contact``: per-type contact constants, window width and Stribeck curve (docs/model.md §7.5).

    K_n = pi/4 E* L_c with 1/E* = (1 - nu_r^2)/E_r + (1 - nu_roller^2)/E_roller, D_n = zeta_n K_n; lateral
    constants equal the normal ones; alignment constants K_n (b/2 - L_c/4)^2.

    Returns:
        (types by name, window kappa [1/m], friction curve).
    """
    kappa = rc.float("window_kappa_1_m", positive=True)
    Er = rc.float("E_rubber_Pa", positive=True)
    nur = rc.float("poisson_rubber", min=0.0, max=0.5)
    Eal = rc.float("E_roller_Pa", positive=True)
    nual = rc.float("poisson_roller", min=0.0, max=0.5)
    zn = rc.float("normal_damping_ratio", min=0.0)
    Estar = 1.0 / ((1 - nur**2) / Er + (1 - nual**2) / Eal)
    ty = rc.section("types")
    types = {}
    for name in ("sprocket", "idler", "road_wheel"):
        q = ty.section(name)
        lar = q.float("width_m", positive=True)
        Lc = q.float("contact_length_m", positive=True)
        tang = q.str("tangential", choices=("viscous", "friction"))
        Dt = q.float("tangential_damping_Ns_m", 0.0, min=0.0)
        q.done()
        Kn = math.pi / 4 * Estar * Lc
        Dn = Kn * zn
        arm2 = (lar / 2 - Lc / 4) ** 2
        types[name] = RollerContactType(
            Kn=Kn,
            Dn=Dn,
            Kl=Kn,
            Dl=Dn,
            Krx=Kn * arm2,
            Drx=Dn * arm2,
            Kry=Kn * arm2,
            Dry=Kn * arm2 * zn,
            viscous=(tang == "viscous"),
            Dt=Dt,
        )
        if tang == "viscous" and Dt <= 0:
            raise SpecError(
                f"{rc.source}: roller_contact.types.{name}.tangential_damping_Ns_m must be > 0 for viscous"
            )
    ty.done()
    fq = rc.section("friction")
    fc = friction_curve(
        fq.float("mu_s", min=0.0, max=5.0),
        fq.float("mu_k", min=0.0, max=5.0),
        fq.float("v_e1_m_s", positive=True),
        fq.float("v_e2_m_s", positive=True),
        fq.float("k_v_s_m", min=0.0),
    )
    fq.done()
    rc.done()
    return types, kappa, fc


def parse_terrain_contact(tc: Section) -> TerrainContactSpec:
    """``terrain_contact``: the vehicle's track-terrain constants (docs/model.md §8); 2 patches only."""
    tcs = TerrainContactSpec(
        n_lateral=tc.int("n_lateral", min=1, max=2),
        E_rubber=tc.float("E_rubber_Pa", positive=True),
        rubber_damping=tc.float("rubber_damping_Pa_s_m", min=0.0),
        rate_delay=tc.float("rate_delay_s", positive=True, max=0.1),
        shear_reset_rate=tc.float("shear_reset_rate_1_s", positive=True),
        direction_speed_floor=tc.float("direction_speed_floor_m_s", positive=True),
        bulldozing_speed_ramp=tc.float("bulldozing_speed_ramp_m_s", positive=True),
        step_sharpness=tc.float("step_sharpness_s_m", positive=True),
        rigid_threshold=tc.float("rigid_threshold_m", min=0.0),
        shear_scheme={"backward_euler": 0, "trapezoidal": 1}[
            tc.str("shear_scheme", choices=("backward_euler", "trapezoidal"))
        ],
        far_height=tc.float("far_height_m", positive=True, max=10.0),
        jacobian_velocity_chord=tc.float("jacobian_velocity_chord_m_s", positive=True, max=1.0),
    )
    if tcs.n_lateral != 2:
        raise SpecError(
            f"{tc.source}: terrain_contact.n_lateral = {tcs.n_lateral}: "
            "only 2 lateral patches are implemented"
        )
    tc.done()
    return tcs


def compensate_link_masses(proto: VehicleSpec) -> VehicleSpec:
    """The vehicle with the massless links' stand-in masses taken out of the chassis (docs/model.md §15).

    The stand-in bodies (``suspension.massless_links.mass_kg`` each, at :meth:`VehicleSpec.link_positions`)
    are taken from the chassis mass and first moment, so that the vehicle's total mass and centre of mass
    stay exactly those of the spec.

    Raises:
        SpecError: the stand-ins weigh as much as the chassis or more.
    """
    ch = proto.chassis
    link_mass = proto.suspension.link_mass
    m_links = 0.0
    mom = np.zeros(3)
    for side in SIDES:
        off = proto.side_offset(side)
        for pos in proto.link_positions().values():
            m_links += link_mass
            mom += link_mass * np.array([pos[0], off, pos[1]])
    m_ch = ch.mass - m_links
    if m_ch <= 0:
        raise SpecError(
            f"{proto.source}: suspension.massless_links.mass_kg = {link_mass} "
            "is too large for the chassis mass"
        )
    com_ch = (ch.mass * ch.com - mom) / m_ch
    return replace(proto, chassis=ChassisSpec(m_ch, com_ch, ch.inertia, ch.track_gauge, ch.reference_point))


def vehicle_files(params_dir: Path, variant: str) -> list[Path]:
    """The parameter files a vehicle variant reads (its file, its base chain and the layout file)."""
    from bunker.spec._reader import load_yaml

    vdir = params_dir / "vehicle"
    path = vdir / f"{variant}.yaml"
    if not path.is_file():
        valid = sorted(p.stem for p in vdir.glob("*.yaml") if not p.stem.startswith("track_layout"))
        raise SpecError(f"unknown vehicle variant {variant!r} ({path} not found); valid: {', '.join(valid)}")
    files = [path]
    seen = {path}
    data = load_yaml(path)
    while data.get("base"):
        bpath = vdir / str(data["base"])
        if bpath in seen:
            raise SpecError(f"{path}: circular 'base' chain at {bpath}")
        if not bpath.is_file():
            raise SpecError(f"{path}: base file {bpath} not found")
        files.append(bpath)
        seen.add(bpath)
        data = load_yaml(bpath)
    return files
