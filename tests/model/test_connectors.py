"""The connector kernel (``solver.connectors: kernel``): the same forces as Exudyn's connectors, and an
exact Jacobian (against central differences of its own forces)."""

from __future__ import annotations

import exudyn as exu
import numpy as np
import pytest

from bunker.conventions import M_AUTHORS
from bunker.model.adapter import NC
from bunker.model.build import DriveFunctions, build_model
from bunker.model.connectors import (
    LAW_CHAIN,
    LAW_STOP,
    Bushings,
    ConnectorModel,
    Torsions,
    connector_forces,
    connector_jacobian,
    connector_work,
)
from bunker.spec import load_setup

AXIS_ROT = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]])


def _unit_ep(rng, n):
    p = rng.normal(size=(n, 4))
    return p / np.linalg.norm(p, axis=1, keepdims=True)


def _normalised_state(mbs, q, qt):
    """Euler parameters of every node normalised, their rates tangent (what the solver's constraint
    keeps); q, qt absolute coordinates (modified in place)."""
    for nd in range(mbs.systemData.NumberOfNodes()):
        if mbs.GetNode(nd)["nodeType"] != "RigidBodyEP":
            continue
        i = mbs.GetNodeODE2Index(nd)
        p = q[i + 3 : i + 7] / np.linalg.norm(q[i + 3 : i + 7])
        q[i + 3 : i + 7] = p
        qt[i + 3 : i + 7] -= p * (p @ qt[i + 3 : i + 7])


def _ode2_rhs(model, dq, dqt):
    sd = model.mbs.systemData
    solver = exu.MainSolverImplicitSecondOrder()
    ss = exu.SimulationSettings()
    ss.linearSolver.solverType = exu.LinearSolverType.EigenSparse
    solver.InitializeSolver(model.mbs, ss)
    sd.SetODE2Coordinates(list(dq), configuration=exu.ConfigurationType.Current)
    sd.SetODE2Coordinates_t(list(dqt), configuration=exu.ConfigurationType.Current)
    solver.ComputeODE2RHS(model.mbs)
    return np.array(solver.GetSystemResidual())[: len(dq)]


def test_kernel_connectors_give_exudyns_forces():
    """Every generalized force of the whole system (bodies, joints' absence aside: the ODE2 RHS) with the
    bushings, chains and stops in the kernel equals the one with Exudyn's connectors, at a state with
    every element displaced and turning (normalised Euler parameters), the chains wound up and a stop
    beyond its limit."""
    setup = load_setup("fig15")
    exp = setup.experiment
    drive = DriveFunctions(
        angle={"left": lambda t: 0.02, "right": lambda t: -0.03},
        speed={"left": lambda t: 1.5, "right": lambda t: -2.0},
    )
    rng = np.random.default_rng(3)
    rhs = {}
    counts = {}
    state = None
    for mode in ("exudyn", "kernel"):
        m = build_model(
            setup.vehicle, setup.terrain, exp.start_rp, exp.yaw, drive, contacts=False, connectors=mode
        )
        m.mbs.Assemble()
        counts[mode] = (m.n_bushings, m.connectors is not None)
        if state is None:
            sd = m.mbs.systemData
            ref = np.array(sd.GetODE2Coordinates(configuration=exu.ConfigurationType.Reference))
            q = ref + rng.normal(size=ref.size) * 2e-3
            qt = rng.normal(size=ref.size) * 0.2
            cart = m.mbs.GetObject(m.sides["left"].links["front_cart"])["nodeNumber"]
            i = m.mbs.GetNodeODE2Index(cart)
            half = 0.5 * 0.1  # 0.1 rad about the lateral axis: beyond the 3 deg stop
            q[i + 3 : i + 7] = [np.cos(half), 0.0, np.sin(half), 0.0]
            _normalised_state(m.mbs, q, qt)
            state = (q - ref, qt)
        rhs[mode] = _ode2_rhs(m, *state)
    assert counts == {"exudyn": (160, False), "kernel": (160, True)}
    scale = np.abs(rhs["exudyn"]).max()
    assert scale > 1e5  # the bushings are loaded
    np.testing.assert_allclose(rhs["kernel"], rhs["exudyn"], rtol=0, atol=1e-12 * scale)


def _small_model(rng):
    """Four nodes: a bushing 0-1 with the track's constants, a chain 2-3 and two stops (limit 0.05 rad:
    one node pair turned beyond it, one within)."""
    setup = load_setup("fig15")
    tr = setup.vehicle.track
    susp = setup.vehicle.suspension
    ref = np.zeros(5 * NC)
    for n in range(5):
        ref[n * NC : n * NC + 3] = rng.normal(size=3) * 0.05
        ref[n * NC + 3] = 1.0
    bushings = Bushings(
        nodes=np.array([[0, 1]], np.int64),
        lever=np.array([[tr.element_length, 0.0, 0.0]]),
        axes=np.ascontiguousarray(M_AUTHORS, dtype=float),
        stiffness=np.asarray(tr.bushing_stiffness, float)[None, :],
        damping=np.asarray(tr.bushing_damping, float)[None, :],
    )
    torsions = Torsions(
        nodes=np.array([[2, 3], [3, 4], [4, 3]], np.int64),
        axes=np.tile(AXIS_ROT, (3, 1, 1)),
        law=np.array([LAW_CHAIN, LAW_STOP, LAW_STOP], np.int64),
        params=np.array(
            [
                [1.0e4, 50.0, 1.0],
                [susp.stop_limit, susp.stop_stiffness, susp.stop_damping],
                [0.0, susp.stop_stiffness, susp.stop_damping],
            ]
        ),
    )
    return ConnectorModel(ref, bushings, torsions)


@pytest.mark.parametrize(("fq", "fqt"), [(1.0, 0.0), (0.0, 1.0), (4.0e-6, 2.0e-3)])
def test_connector_jacobian_is_the_derivative_of_the_forces(fq, fqt):
    """connector_jacobian = -(fq dQ/dq + fqt dQ/dq_t) by central differences (relative step 1e-6), for a
    bushing, a chain and the stops (one beyond its limit), at a general state."""
    rng = np.random.default_rng(7)
    model = _small_model(rng)
    n = model.reference.size
    ep = _unit_ep(rng, 5) * np.array([1.0, 0.05, 0.05, 0.05])[None, :]
    ep /= np.linalg.norm(ep, axis=1, keepdims=True)
    ep[4] = [np.cos(0.05), 0.0, np.sin(0.05), 0.0]  # node 4 turned 0.1 rad about y (stop axis) against 3
    ep[3] = [1.0, 0.0, 0.0, 0.0]
    q = np.zeros(n)
    qt = rng.normal(size=n) * 0.3
    for k in range(5):
        q[k * NC : k * NC + 3] = rng.normal(size=3) * 1e-3
        q[k * NC + 3 : k * NC + 7] = ep[k] - model.reference[k * NC + 3 : k * NC + 7]
    q[NC : NC + 3] += [0.028, 0.0, 0.0]  # node 1 near marker A of node 0
    drive = np.array([[0.3, 1.0], [0.1, -2.0]])
    wk = connector_work()

    def forces(qq, qqt):
        out = np.zeros(n)
        connector_forces(qq, qqt, model, drive, wk, out)
        return out

    cap = 5 * (2 * NC) ** 2
    rows, cols, vals = np.zeros(cap, np.int64), np.zeros(cap, np.int64), np.zeros(cap)
    cnt = connector_jacobian(q, qt, fq, fqt, model, drive, wk, rows, cols, vals)
    J = np.zeros((n, n))
    np.add.at(J, (rows[:cnt], cols[:cnt]), vals[:cnt])
    J_fd = np.zeros((n, n))
    for c in range(n):
        hq = 1e-6 * max(abs(q[c] + model.reference[c]), 1e-2)
        ht = 1e-6 * max(abs(qt[c]), 1e-2)
        dq = np.zeros(n)
        dq[c] = 1.0
        col = np.zeros(n)
        if fq:
            col += fq * (forces(q + hq * dq, qt) - forces(q - hq * dq, qt)) / (2 * hq)
        if fqt:
            col += fqt * (forces(q, qt + ht * dq) - forces(q, qt - ht * dq)) / (2 * ht)
        J_fd[:, c] = -col
    scale = np.abs(J_fd).max()
    assert scale > 0.0
    np.testing.assert_allclose(J, J_fd, rtol=0, atol=2e-6 * scale)
    # each connector's own block, to its own scale: the bushing, the chain, the stop beyond its limit
    for a, b in ((0, 1), (2, 3), (3, 4)):
        sl = (slice(a * NC, a * NC + NC), slice(b * NC, b * NC + NC))
        block = np.abs(J_fd[sl]).max()
        assert block > 0.0, (a, b)
        np.testing.assert_allclose(J[sl], J_fd[sl], rtol=0, atol=1e-5 * block)
