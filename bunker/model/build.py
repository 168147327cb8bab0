"""Build the Exudyn multibody model of the Bunker Pro from a :class:`bunker.spec.VehicleSpec`.

Topology per side (docs/model.md §4): sprocket on the spring-loaded swing arm (tensioner), idler bracket
with both idlers, upper wheel on the chassis, two bogie arms on a common pivot with their spring,
two carts with +-3 deg rotational stops, four road wheels; the motor drives the sprocket through the
compliant 1:1 chain (a torsional spring-damper whose reference angle and rate are the 50 Hz filtered
input, precomputed by :mod:`bunker.sim.inputs`); the track is a closed chain of N rigid elements
joined by 6-DOF bushings (``ObjectConnectorRigidBodySpringDamper``, the authors' element axes so that
stiffness order and Cardan angles match docs/model.md §6.3). Roller-track and track-terrain contacts are
one ``ObjectGenericODE2`` driven by :class:`bunker.model.adapter.ContactKernel`.

Massless links (arms, bracket, carts) are rigid bodies with small stand-in masses joined by revolute
constraints; their mass is taken from the chassis so total mass and CoM are those of the spec
(see params/README.md and tests/model/test_build.py for the sensitivity check). The drive frame needs
no body: its angle is a known function of time.

All bodies use Euler-parameter nodes (no singularity for any yaw or the 360 deg element rotations).
This module builds topology only: it reads no files and picks no solver settings.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

import exudyn as exu
import numpy as np
from exudyn.itemInterface import (
    MarkerBodyRigid,
    ObjectConnectorRigidBodySpringDamper,
    ObjectGenericODE2,
)
from exudyn.utilities import RigidBodyInertia

from bunker.conventions import GRAVITY_W, M_AUTHORS, rot_y, rot_z
from bunker.model.adapter import ContactKernel
from bunker.model.connectors import (
    LAW_CHAIN,
    LAW_STOP,
    Bushings,
    ConnectorKernel,
    ConnectorModel,
    Torsions,
)
from bunker.spec import SIDES, TerrainSpec, VehicleSpec

LINK_PARENT = {
    "sprocket_arm": ("chassis", "sprocket_arm_pivot"),
    "idler_bracket": ("chassis", "idler_bracket_pivot"),
    "front_arm": ("chassis", "bogie_pivot"),
    "rear_arm": ("chassis", "bogie_pivot"),
    "front_cart": ("front_arm", "front_cart_pivot"),
    "rear_cart": ("rear_arm", "rear_cart_pivot"),
}
ROLLER_PARENT = {
    "sprocket": "sprocket_arm",
    "idler_1": "idler_bracket",
    "idler_2": "idler_bracket",
    "upper_wheel": "chassis",
    "road_wheel_1": "front_cart",
    "road_wheel_2": "front_cart",
    "road_wheel_3": "rear_cart",
    "road_wheel_4": "rear_cart",
}


CONNECTORS = ("exudyn", "kernel")
"""How :func:`build_model` evaluates the bushings, chains and cart stops (``solver.connectors``)."""


@dataclass
class SideHandles:
    """Exudyn indices of one track side.

    ``chain`` and ``stops`` are the Exudyn connectors of the chain and the cart stops: -1 and empty when
    they are evaluated by the connector kernel (``build_model(..., connectors="kernel")``).
    """

    links: dict[str, int] = field(default_factory=dict)
    rollers: list[int] = field(default_factory=list)
    roller_nodes: list[int] = field(default_factory=list)
    elements: list[int] = field(default_factory=list)
    element_nodes: list[int] = field(default_factory=list)
    chain: int = -1
    stops: list[int] = field(default_factory=list)


@dataclass
class DriveFunctions:
    """Motor angle phi_d(t) [rad] and speed w(t) [rad/s] per side (after the 50 Hz filter)."""

    angle: dict[str, Callable[[float], float]]
    speed: dict[str, Callable[[float], float]]


@dataclass
class BuiltModel:
    """The assembled Exudyn system with grouped handles.

    Attributes:
        sc, mbs: Exudyn SystemContainer and MainSystem.
        vehicle: the spec it was built from.
        chassis, chassis_node: chassis body and node index.
        sides: "left"/"right" -> SideHandles.
        kernel: the contact kernel (states, user functions).
        contact_object: the GenericODE2 index.
        R0: initial chassis rotation (3x3); origin0: initial chassis frame origin (world) [m].
        n_joints: revolute joints; n_bushings: bushing connectors.
        connectors: the connector kernel when the bushings, chains and stops are one compiled object
            (``build_model(..., connectors="kernel")``), else None (Exudyn connectors).
        start: how the model starts (run.json ``settled_start``): ``{"initial_state": "layout"}``, or the
            settled start's summary when :func:`bunker.sim.settle.apply_full` set its state.
    """

    sc: exu.SystemContainer
    mbs: exu.MainSystem
    vehicle: VehicleSpec
    chassis: int
    chassis_node: int
    sides: dict[str, SideHandles]
    kernel: ContactKernel
    contact_object: int
    R0: np.ndarray
    origin0: np.ndarray
    n_joints: int = 0
    n_bushings: int = 0
    bodies: list[int] = field(default_factory=list)
    start: dict = field(default_factory=lambda: {"initial_state": "layout"})
    connectors: ConnectorKernel | None = None


def _inertia(mass: float, inertia_com: np.ndarray, com: np.ndarray) -> RigidBodyInertia:
    return RigidBodyInertia(
        mass=mass, inertiaTensor=np.asarray(inertia_com), com=np.asarray(com), inertiaTensorAtCOM=True
    )


def _stop_torque(lim: float, k: float, d: float):
    """Cart stop law (docs/model.md §4.5) as a TorsionalSpringDamper user function [N m]."""

    def uf(mbs, t, itemNumber, rotation, angularVelocity, stiffness, damping, offset):  # noqa: N803
        if rotation > lim:
            return max(0.0, k * (rotation - lim) + d * angularVelocity)
        if rotation < -lim:
            return min(0.0, k * (rotation + lim) + d * angularVelocity)
        return 0.0

    return uf


def _chain_torque(k: float, d: float, angle: Callable[[float], float], speed: Callable[[float], float]):
    """Chain law k (phi - phi_d(t)) + d (w - w_d(t)) (docs/model.md §4.6) as a user function [N m]."""

    def uf(mbs, t, itemNumber, rotation, angularVelocity, stiffness, damping, offset):  # noqa: N803
        return k * (rotation - angle(t)) + d * (angularVelocity - speed(t))

    return uf


def initial_chassis_pose(
    vehicle: VehicleSpec, start_rp: np.ndarray, yaw: float
) -> tuple[np.ndarray, np.ndarray]:
    """Initial chassis frame origin (world) [m] and rotation from the RP start position and yaw."""
    R0 = rot_z(yaw)
    origin = np.asarray(start_rp, float) - R0 @ vehicle.chassis.reference_point
    return origin, R0


def build_model(
    vehicle: VehicleSpec,
    terrain: TerrainSpec,
    start_rp: np.ndarray,
    yaw: float,
    drive: DriveFunctions,
    sides: tuple[str, ...] = SIDES,
    contacts: bool = True,
    connectors: str = "exudyn",
) -> BuiltModel:
    """Create the Exudyn system (not yet assembled) for the vehicle at its initial pose.

    Args:
        vehicle: vehicle spec (project frame).
        terrain: terrain spec used by the contact kernel.
        start_rp: initial world position of the reference point RP [m].
        yaw: initial yaw about world z [rad].
        drive: filtered motor angle/speed functions of time per side.
        sides: which tracks to build (both for the vehicle).
        contacts: add the roller-track / track-terrain contact object (False only for topology tests).
        connectors: how the bushings, chains and cart stops are evaluated (the same laws):
            ``"exudyn"``, one Exudyn connector each; ``"kernel"``, all of them in one ``ObjectGenericODE2``
            driven by :class:`bunker.model.connectors.ConnectorKernel` (compiled, exact Jacobian).

    Raises:
        ValueError: ``connectors`` is neither.
    """
    if connectors not in CONNECTORS:
        raise ValueError(f"build_model: connectors {connectors!r} unknown; valid: {', '.join(CONNECTORS)}")
    in_kernel = connectors == "kernel"
    bushing_rows: list[tuple[int, int, np.ndarray]] = []  # (element body i, body j, lever) per bushing
    torsion_rows: list[tuple[int, int, int, tuple[float, float, float]]] = []  # bodies a, b, law, params
    sc = exu.SystemContainer()
    mbs = sc.AddSystem()
    origin, R0 = initial_chassis_pose(vehicle, start_rp, yaw)
    lateral = R0 @ np.array([0.0, 1.0, 0.0])
    g = list(GRAVITY_W)
    ep = exu.NodeType.RotationEulerParameters

    def world(p_c: np.ndarray) -> np.ndarray:
        return origin + R0 @ p_c

    ch = vehicle.chassis
    chassis = mbs.CreateRigidBody(
        name="chassis",
        referencePosition=list(origin),
        referenceRotationMatrix=R0,
        inertia=_inertia(ch.mass, ch.inertia, ch.com),
        gravity=g,
        nodeType=ep,
    )
    bodies = [chassis]
    n_joints = 0
    n_bushings = 0
    handles: dict[str, SideHandles] = {}
    susp = vehicle.suspension
    tr = vehicle.track
    link_pos = vehicle.link_positions()
    axis_rot = np.array(
        [[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]]
    )  # columns: marker x, y, z; z = body +y

    for side in sides:
        off = vehicle.side_offset(side)
        h = SideHandles()

        def pc(xz, off=off):
            return np.array([xz[0], off, xz[1]])

        body_of = {"chassis": chassis}
        ref_of = {"chassis": origin}
        for name in LINK_PARENT:
            pos = world(pc(link_pos[name]))
            inertia = np.eye(3) * susp.link_inertia
            b = mbs.CreateRigidBody(
                name=f"{side}_{name}",
                referencePosition=list(pos),
                referenceRotationMatrix=R0,
                inertia=_inertia(susp.link_mass, inertia, np.zeros(3)),
                gravity=g,
                nodeType=ep,
            )
            h.links[name] = b
            body_of[name] = b
            ref_of[name] = pos
            bodies.append(b)
        for name, (parent, pivot) in LINK_PARENT.items():
            mbs.CreateRevoluteJoint(
                name=f"{side}_{name}_joint",
                itemNumbers=[body_of[parent], body_of[name]],
                position=list(world(pc(susp.points[pivot]))),
                axis=list(lateral),
                useGlobalFrame=True,
                show=False,
            )
            n_joints += 1
        for r in vehicle.rollers:
            pos = world(pc(r.center))
            b = mbs.CreateRigidBody(
                name=f"{side}_{r.name}",
                referencePosition=list(pos),
                referenceRotationMatrix=R0,
                inertia=_inertia(r.mass, np.diag(r.inertia), np.zeros(3)),
                gravity=g,
                nodeType=ep,
            )
            h.rollers.append(b)
            h.roller_nodes.append(mbs.GetObject(b)["nodeNumber"])
            bodies.append(b)
            mbs.CreateRevoluteJoint(
                name=f"{side}_{r.name}_joint",
                itemNumbers=[body_of[ROLLER_PARENT[r.name]], b],
                position=list(pos),
                axis=list(lateral),
                useGlobalFrame=True,
                show=False,
            )
            n_joints += 1
        # springs (docs/model.md §4.4)
        for s in susp.springs:
            pa, pb = world(pc(s.point_a)), world(pc(s.point_b))
            ba, bb = body_of[s.body_a], body_of[s.body_b]
            mbs.CreateSpringDamper(
                name=f"{side}_{s.name}_spring",
                itemNumbers=[ba, bb],
                localPosition0=list(R0.T @ (pa - ref_of[s.body_a])),
                localPosition1=list(R0.T @ (pb - ref_of[s.body_b])),
                referenceLength=s.rest_length,
                stiffness=s.stiffness,
                damping=s.damping,
                show=False,
            )
        # cart stops (docs/model.md §4.5): torque about the lateral axis between arm and cart
        stop_uf = _stop_torque(susp.stop_limit, susp.stop_stiffness, susp.stop_damping)

        for arm, cart in (("front_arm", "front_cart"), ("rear_arm", "rear_cart")):
            if in_kernel:
                law = (susp.stop_limit, susp.stop_stiffness, susp.stop_damping)
                torsion_rows.append((body_of[arm], body_of[cart], LAW_STOP, law))
                continue
            pivot = world(pc(susp.points[LINK_PARENT[cart][1]]))
            m0 = mbs.AddMarker(
                MarkerBodyRigid(
                    bodyNumber=body_of[arm],
                    localHT=exu.HT(axis_rot, R0.T @ (pivot - ref_of[arm])),
                    visualization={"show": False},
                )
            )
            m1 = mbs.AddMarker(
                MarkerBodyRigid(
                    bodyNumber=body_of[cart],
                    localHT=exu.HT(axis_rot, R0.T @ (pivot - ref_of[cart])),
                    visualization={"show": False},
                )
            )
            nd = mbs.AddNode(
                exu.itemInterface.NodeGenericData(numberOfDataCoordinates=1, initialCoordinates=[0.0])
            )
            h.stops.append(
                mbs.AddObject(
                    exu.itemInterface.ObjectConnectorTorsionalSpringDamper(
                        name=f"{side}_{cart}_stop",
                        markerNumbers=[m0, m1],
                        nodeNumber=nd,
                        springTorqueUserFunction=stop_uf,
                    )
                )
            )
        # chain (docs/model.md §4.6): torque k (phi - phi_d(t)) + d (w - w_d(t)) between chassis and sprocket
        sprocket = h.rollers[0]
        spos = world(pc(vehicle.rollers[0].center))
        if in_kernel:
            side_index = float(sides.index(side))
            law = (vehicle.drive.chain_stiffness, vehicle.drive.chain_damping, side_index)
            torsion_rows.append((chassis, sprocket, LAW_CHAIN, law))
        else:
            dr = vehicle.drive
            phi_d, w_d = drive.angle[side], drive.speed[side]
            chain_uf = _chain_torque(dr.chain_stiffness, dr.chain_damping, phi_d, w_d)
            m0 = mbs.AddMarker(
                MarkerBodyRigid(
                    bodyNumber=chassis,
                    localHT=exu.HT(axis_rot, R0.T @ (spos - origin)),
                    visualization={"show": False},
                )
            )
            m1 = mbs.AddMarker(
                MarkerBodyRigid(
                    bodyNumber=sprocket, localHT=exu.HT(axis_rot, np.zeros(3)), visualization={"show": False}
                )
            )
            nd = mbs.AddNode(
                exu.itemInterface.NodeGenericData(numberOfDataCoordinates=1, initialCoordinates=[0.0])
            )
            h.chain = mbs.AddObject(
                exu.itemInterface.ObjectConnectorTorsionalSpringDamper(
                    name=f"{side}_chain",
                    markerNumbers=[m0, m1],
                    nodeNumber=nd,
                    springTorqueUserFunction=chain_uf,
                )
            )
        # track elements (docs/model.md §6)
        for i in range(tr.n):
            p = world(pc(tr.layout_xz[i]))
            Ri = R0 @ rot_y(tr.layout_pitch[i])
            b = mbs.CreateRigidBody(
                name=f"{side}_element_{i + 1}",
                referencePosition=list(p),
                referenceRotationMatrix=Ri,
                inertia=_inertia(tr.element_mass[i], tr.element_inertia[i], tr.element_com[i]),
                gravity=g,
                nodeType=ep,
                show=False,
            )
            h.elements.append(b)
            h.element_nodes.append(mbs.GetObject(b)["nodeNumber"])
            bodies.append(b)
        K = np.diag(tr.bushing_stiffness)
        D = np.diag(tr.bushing_damping)
        for i in range(tr.n):
            j = (i + 1) % tr.n
            n_bushings += 1
            if in_kernel:
                bushing_rows.append((h.elements[i], h.elements[j], np.array([tr.element_length, 0.0, 0.0])))
                continue
            ma = mbs.AddMarker(
                MarkerBodyRigid(
                    bodyNumber=h.elements[i],
                    localHT=exu.HT(M_AUTHORS, np.array([tr.element_length, 0.0, 0.0])),
                    visualization={"show": False},
                )
            )
            mb = mbs.AddMarker(
                MarkerBodyRigid(
                    bodyNumber=h.elements[j],
                    localHT=exu.HT(M_AUTHORS, np.zeros(3)),
                    visualization={"show": False},
                )
            )
            mbs.AddObject(
                ObjectConnectorRigidBodySpringDamper(
                    name=f"{side}_bushing_{i + 1}",
                    markerNumbers=[ma, mb],
                    stiffness=K,
                    damping=D,
                    useIntrinsicFormulation=False,
                )
            )
        handles[side] = h

    # one GenericODE2 over every element and roller node (local order: per side elements then rollers)
    nodes: list[int] = []
    for side in sides:
        nodes += handles[side].element_nodes + handles[side].roller_nodes
    ref = np.concatenate([np.asarray(mbs.GetNode(n)["referenceCoordinates"], float) for n in nodes])
    kernel = ContactKernel(vehicle, terrain, ref, n_sides=len(sides))
    contact = -1
    if contacts:
        contact = mbs.AddObject(
            ObjectGenericODE2(
                name="contacts",
                nodeNumbers=nodes,
                forceUserFunction=kernel.force,
                jacobianUserFunction=kernel.jacobian,
            )
        )
    connector_kernel = None
    if in_kernel:
        connector_kernel = _add_connector_object(
            mbs, vehicle, bushing_rows, torsion_rows, axis_rot, [drive.angle[s] for s in sides],
            [drive.speed[s] for s in sides],
        )  # fmt: skip
    chassis_node = mbs.GetObject(chassis)["nodeNumber"]
    return BuiltModel(
        sc=sc,
        mbs=mbs,
        vehicle=vehicle,
        chassis=chassis,
        chassis_node=chassis_node,
        sides=handles,
        kernel=kernel,
        contact_object=contact,
        R0=R0,
        origin0=origin,
        n_joints=n_joints,
        n_bushings=n_bushings,
        bodies=bodies,
        connectors=connector_kernel,
    )


def _add_connector_object(mbs, vehicle, bushing_rows, torsion_rows, torsion_axes, drive_angle, drive_speed):
    """One ``ObjectGenericODE2`` over the connectors' nodes with :class:`ConnectorKernel` as its user
    functions; returns the kernel.

    Args:
        bushing_rows: (element body i, element body j, lever of marker A in i's frame [m]) per bushing.
        torsion_rows: (body a, body b, law, params) per torsional connector (:data:`Torsions`).
        torsion_axes: (3, 3) rotation of the torsional connectors' markers in their node frames.
        drive_angle, drive_speed: per side, phi_d(t) [rad] and w_d(t) [rad/s].
    """
    tr = vehicle.track
    nodes: list[int] = []
    local: dict[int, int] = {}

    def node_of(body: int) -> int:
        n = mbs.GetObject(body)["nodeNumber"]
        if n not in local:
            local[n] = len(nodes)
            nodes.append(n)
        return local[n]

    nb = len(bushing_rows)
    bushings = Bushings(
        nodes=np.array([(node_of(i), node_of(j)) for i, j, _ in bushing_rows], np.int64).reshape(nb, 2),
        lever=np.array([lev for _, _, lev in bushing_rows], float).reshape(nb, 3),
        axes=np.ascontiguousarray(M_AUTHORS, dtype=float),
        stiffness=np.tile(np.asarray(tr.bushing_stiffness, float), (nb, 1)),
        damping=np.tile(np.asarray(tr.bushing_damping, float), (nb, 1)),
    )
    nt = len(torsion_rows)
    torsions = Torsions(
        nodes=np.array([(node_of(a), node_of(b)) for a, b, _, _ in torsion_rows], np.int64).reshape(nt, 2),
        axes=np.tile(np.asarray(torsion_axes, float), (nt, 1, 1)),
        law=np.array([law for _, _, law, _ in torsion_rows], np.int64),
        params=np.array([p for _, _, _, p in torsion_rows], float).reshape(nt, 3),
    )
    ref = np.concatenate([np.asarray(mbs.GetNode(n)["referenceCoordinates"], float) for n in nodes])
    kernel = ConnectorKernel(ConnectorModel(ref, bushings, torsions), drive_angle, drive_speed)
    mbs.AddObject(
        ObjectGenericODE2(
            name="connectors",
            nodeNumbers=nodes,
            forceUserFunction=kernel.force,
            jacobianUserFunction=kernel.jacobian,
        )
    )
    return kernel


def mass_properties(model: BuiltModel) -> tuple[float, np.ndarray]:
    """Total mass [kg] and CoM (world) [m] of the built model, from Exudyn's own bodies."""
    mbs = model.mbs
    m_tot = 0.0
    mc = np.zeros(3)
    for b in model.bodies:
        obj = mbs.GetObject(b)
        m = float(obj["mass"])
        com_local = np.asarray(obj["centerOfMass"], float)
        pos = np.asarray(
            mbs.GetObjectOutputBody(
                b,
                exu.OutputVariableType.Position,
                localPosition=list(com_local),
                configuration=exu.ConfigurationType.Reference,
            )
        )
        m_tot += m
        mc += m * pos
    return m_tot, mc / m_tot


@dataclass
class ModelState:
    """A state of the built model's Exudyn system and of its contact kernel (the settled start).

    Attributes:
        ode2, ode2_t: ODE2 coordinates (displacements from the reference configuration) [m, -] and
            their rates [m/s, 1/s] (n_ode2,).
        ode1: ODE1 coordinates (none in this model) (n_ode1,).
        ae: algebraic coordinates (the joints' Lagrange multipliers, the Newton start) (n_ae,).
        data: data coordinates (the turn counters of the chain and stop connectors) (n_data,).
        kernel: the contact kernel's arrays by name (:func:`kernel_arrays`).
    """

    ode2: np.ndarray
    ode2_t: np.ndarray
    ode1: np.ndarray
    ae: np.ndarray
    data: np.ndarray
    kernel: dict[str, np.ndarray]


def model_state(model: BuiltModel) -> ModelState:
    """The current state of the model (after a solve: the state at its end time)."""
    sd = model.mbs.systemData
    q, qt, ode1, ae, data = (np.array(a, float) for a in sd.GetSystemState(exu.ConfigurationType.Current))
    return ModelState(q, qt, ode1, ae, data, kernel_arrays(model.kernel))


def set_model_state(model: BuiltModel, state: ModelState, time_shift: float = 0.0) -> None:
    """Start an assembled model from ``state``: Exudyn's initial and current configuration, the kernel's.

    The solver starts from the initial configuration; the current one is what the first sample reads.

    Args:
        time_shift: added to the kernel's committed and history times [s] (a state taken at t = T
            starts the run at t = 0 with ``time_shift = -T``).

    Raises:
        ValueError: the state does not fit the model (coordinate counts).
    """
    sd = model.mbs.systemData
    layout = [np.asarray(a) for a in sd.GetSystemState(exu.ConfigurationType.Current)]
    arrays = [state.ode2, state.ode2_t, state.ode1, state.ae, state.data]
    names = ("ode2", "ode2_t", "ode1", "ae", "data")
    for name, have, want in zip(names, arrays, layout, strict=True):
        if np.shape(have) != np.shape(want):
            raise ValueError(
                f"model state: {name} has shape {np.shape(have)}, the model needs {np.shape(want)}"
            )
    values = [list(map(float, a)) for a in arrays]
    for cfg in (exu.ConfigurationType.Initial, exu.ConfigurationType.Current):
        sd.SetSystemState(values, configuration=cfg)
    set_kernel_arrays(model.kernel, state.kernel, time_shift)


def kernel_arrays(kernel: ContactKernel) -> dict[str, np.ndarray]:
    """Copies of the contact kernel's evolving arrays by name: ``committed_time``, ``committed.<field>``,
    ``trial.<field>`` (:data:`bunker.forces.track_element.PointStates`), ``history.<field>``,
    ``pair_active``, ``element_active`` (:data:`bunker.model.adapter.KernelState`) and ``residual`` (the
    contact forces of the last residual, which the first sample reads)."""
    st = kernel.state
    out = {"committed_time": st.committed_time.copy()}
    for group in ("committed", "trial", "history"):
        tup = getattr(st, group)
        for name in tup._fields:
            out[f"{group}.{name}"] = np.array(getattr(tup, name))
    out["pair_active"] = st.pair_active.copy()
    out["element_active"] = st.element_active.copy()
    out["residual"] = np.array(kernel.residual)
    return out


def set_kernel_arrays(kernel: ContactKernel, arrays: dict[str, np.ndarray], time_shift: float = 0.0) -> None:
    """Write :func:`kernel_arrays` into a kernel (in place: the user functions hold the arrays).

    Args:
        time_shift: added to the committed time and the history's times [s].

    Raises:
        ValueError: a name is missing or an array's shape differs from the kernel's.
    """
    have = kernel_arrays(kernel)
    missing = sorted(set(have) - set(arrays))
    if missing:
        raise ValueError(f"contact kernel state: missing arrays {', '.join(missing)}")
    for name, cur in have.items():
        if np.shape(arrays[name]) != cur.shape:
            raise ValueError(
                f"contact kernel state: {name} has shape {np.shape(arrays[name])}, the kernel's {cur.shape}"
            )
    st = kernel.state
    st.committed_time[:] = np.asarray(arrays["committed_time"]) + time_shift
    for group in ("committed", "trial", "history"):
        tup = getattr(st, group)
        for name in tup._fields:
            getattr(tup, name)[...] = arrays[f"{group}.{name}"]
    st.history.time[:] += time_shift
    st.pair_active[...] = arrays["pair_active"]
    st.element_active[...] = arrays["element_active"]
    kernel.residual[:] = arrays["residual"]


def _quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product of Euler parameters (e0 scalar first), rows of (n, 4) or (4,)."""
    a0, a1, a2, a3 = a[..., 0], a[..., 1], a[..., 2], a[..., 3]
    b0, b1, b2, b3 = b[..., 0], b[..., 1], b[..., 2], b[..., 3]
    return np.stack(
        [
            a0 * b0 - a1 * b1 - a2 * b2 - a3 * b3,
            a0 * b1 + a1 * b0 + a2 * b3 - a3 * b2,
            a0 * b2 - a1 * b3 + a2 * b0 + a3 * b1,
            a0 * b3 + a1 * b2 - a2 * b1 + a3 * b0,
        ],
        axis=-1,
    )


def moved_state(model: BuiltModel, state: ModelState, pivot: np.ndarray, dyaw: float, shift: np.ndarray):
    """The state moved rigidly in the horizontal plane: turned by ``dyaw`` about the vertical through
    ``pivot``, then shifted by ``shift``.

    Every node is an Euler-parameter rigid-body node (positions and Euler parameters, 7 coordinates);
    positions turn and shift, Euler parameters and their rates are pre-multiplied by the turn's, linear
    velocities turn. The contact states (shear displacements in the element frames, sinkage) are
    unchanged: on a level, uniform terrain the moved state is the same equilibrium.

    Args:
        pivot: world point on the vertical axis of the turn [m] (3,); dyaw: turn about world z [rad];
        shift: world translation [m] (3,).
    """
    from bunker.conventions import rot_z

    mbs = model.mbs
    ref = np.asarray(mbs.systemData.GetODE2Coordinates(configuration=exu.ConfigurationType.Reference), float)
    q = ref + state.ode2
    qt = state.ode2_t.copy()
    Rz = rot_z(dyaw)
    qz = np.array([np.cos(0.5 * dyaw), 0.0, 0.0, np.sin(0.5 * dyaw)])
    pivot = np.asarray(pivot, float)
    for n in range(mbs.systemData.NumberOfNodes()):
        if mbs.GetNode(n)["nodeType"] != "RigidBodyEP":
            continue
        i = mbs.GetNodeODE2Index(n)
        q[i : i + 3] = pivot + Rz @ (q[i : i + 3] - pivot) + shift
        q[i + 3 : i + 7] = _quat_mul(qz, q[i + 3 : i + 7])
        qt[i : i + 3] = Rz @ qt[i : i + 3]
        qt[i + 3 : i + 7] = _quat_mul(qz, qt[i + 3 : i + 7])
    return ModelState(q - ref, qt, state.ode1, state.ae, state.data, state.kernel)
