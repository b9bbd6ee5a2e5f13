"""The comparison methods of #7: whole-history iteration and moving force, against independent
computations and against the Lagrange method. (Lagrange vs coupled on a 3D 5-axle truck on a
continuous bridge is test_crossing_coupling.py::test_lagrange_and_coupled_agree_to_solver_
precision_3d_continuous; it is not repeated here.)"""

from __future__ import annotations

import numpy as np
import pytest
from crossing import SS25, YANG_YAU, make_case, moving_force

import vbi.bridge.solvers
from vbi.coupling import METHODS, CouplingDidNotConverge, march
from vbi.errors import InputError
from vbi.simulate import prepare, simulate

ISO_B = {"profile": "iso8608", "class": "B", "seed": 11}
HARMONIC = {"profile": "harmonic", "amplitude": 0.003, "wavelength": 4.0}
CONTINUOUS = {
    "spans": [30.0, 40.0, 30.0],
    "supports": ["pinned", "pinned", "pinned", "pinned"],
    "elements_per_span": 12,
    "section": {"E": 3.5e10, "I": 3.0, "mass_per_length": 20000.0},
    "damping": {"ratio": 0.02},
}


def rel_diff(a, b):
    return np.abs(a - b).max() / np.abs(b).max()


@pytest.fixture(scope="module")
def truck_on_rough_road():
    case = make_case(
        bridge=dict(SS25, damping={"ratio": 0.03}),
        vehicles=[{"model": "5-axle-articulated", "speed": 25.0, "start": -10.0}],
        road=ISO_B,
        solver={"dt": 2e-3},
    )
    prep = prepare(case)
    return prep, march(prep.system, "lagrange")


def work(result):
    """Iterations per step (mean) or sweeps: the work count of an iterative method."""
    if result.iterations is not None:
        return float(np.mean(result.iterations))
    return result.stats["sweeps"]


@pytest.mark.parametrize("method", ["iterative", "iterative-history"])
def test_iterative_methods_agree_with_lagrange_within_tolerance_and_work_falls(
    method, truck_on_rough_road
):
    prep, ref = truck_on_rough_road
    nb = prep.system.nb
    counts = []
    for tol in (1e-10, 1e-6, 1e-3):
        res = march(prep.system, method, tolerance=tol)
        # the stopping test bounds the last change of the forces by tol x peak; the distance
        # to the fixed point (the Lagrange solution) is that change times ρ/(1 - ρ) for a
        # contraction rate ρ < 0.9, and the deflection error follows the force error: 10 tol
        assert rel_diff(res.contact_force, ref.contact_force) < 10 * tol, tol
        assert rel_diff(res.q[:, :nb], ref.q[:, :nb]) < 10 * tol, tol
        assert rel_diff(res.q[:, nb:], ref.q[:, nb:]) < 10 * tol, tol
        counts.append(work(res))
    assert counts[0] > counts[1] > counts[2], counts
    assert res.factorizations == 2  # bridge and vehicles, factored once whatever the sweeps


@pytest.mark.parametrize(
    "setup",
    [
        {  # a 3D truck (two wheel tracks) on a three-span continuous bridge
            "bridge": CONTINUOUS,
            "vehicles": [{"model": "5-axle-articulated-3d", "speed": 25.0, "start": -15.0}],
            "output": {"sensors": [{"name": "mid2", "x": 50.0}]},
        },
        {  # two vehicles meeting, one a moving force
            "vehicles": [
                {"model": "4-axle-articulated", "speed": 22.0, "start": -14.0},
                {"model": moving_force(8e4), "speed": 18.0, "start": 30.0, "direction": -1},
            ],
        },
    ],
    ids=["3d-continuous", "meeting"],
)
def test_history_iteration_converges_to_the_lagrange_solution(setup):
    case = make_case(road=ISO_B, solver={"dt": 4e-3}, **setup)
    prep = prepare(case)
    ref = march(prep.system, "lagrange")
    res = march(prep.system, "iterative-history", tolerance=1e-11)
    # same discrete equations at the fixed point: agreement to ~10 x the tolerance
    assert rel_diff(res.contact_force, ref.contact_force) < 1e-9
    assert rel_diff(res.q, ref.q) < 1e-9
    assert res.iterations is None and res.stats["sweeps"] >= 3


def _newmark_march(M, C, K, loads, z0, v0):
    """Average-acceleration Newmark written out plainly (dense, no reuse of vbi's solvers)."""
    dt = DT
    a_0 = np.linalg.solve(M, loads[0] - C @ v0 - K @ z0)
    khat = K + 4 / dt**2 * M + 2 / dt * C
    z, v, a = [z0], [v0], [a_0]
    for f in loads[1:]:
        zp, vp, ap = z[-1], v[-1], a[-1]
        rhs = f + M @ (4 / dt**2 * zp + 4 / dt * vp + ap) + C @ (2 / dt * zp + vp)
        z1 = np.linalg.solve(khat, rhs)
        v1 = 2 / dt * (z1 - zp) - vp
        a.append(4 / dt**2 * (z1 - zp) - 4 / dt * vp - ap)
        z.append(z1)
        v.append(v1)
    return np.array(z), np.array(v)


DT = 2e-3


def test_moving_force_equals_a_direct_moving_load_computation():
    """Vehicle alone on the rigid road (its own Newmark march from its M, C, K with tyres),
    then the bridge under those forces through Bridge.load_vector, marched plainly."""
    v, start = 25.0, -10.0
    case = make_case(
        bridge=dict(SS25, damping={"ratio": 0.03}),
        vehicles=[{"model": "5-axle-articulated", "speed": v, "start": start}],
        road=HARMONIC,
        solver={"dt": DT},
    )
    res = simulate(case, coupling="moving-force")
    prep = prepare(case)
    veh, bridge, road, g = prep.vehicles[0], prep.bridge, prep.road, case.gravity
    t = res.t
    x = start + v * t[:, None] - np.asarray(veh.wheel_offset)[None, :]
    r, rd = road.elevation(x.ravel()).reshape(x.shape), v * road.slope(x.ravel()).reshape(x.shape)
    G, kt, ct = np.asarray(veh.wheel_map), np.asarray(veh.tyre_k), np.asarray(veh.tyre_c)
    M, C, K = (np.asarray(a, float) for a in (veh.M, veh.C, veh.K))
    loads = veh.gravity_load(g) + (kt * r + ct * rd) @ G
    z0 = np.linalg.solve(K, veh.gravity_load(g) + G.T @ (kt * r[0]))
    z, zd = _newmark_march(M, C, K, loads, z0, np.zeros_like(z0))
    lam = kt * (r - z @ G.T) + ct * (rd - zd @ G.T)

    on = (x >= 0) & (x <= bridge.length)
    fb = np.array([bridge.load_vector(x[k, on[k]], -lam[k, on[k]]) for k in range(len(t))])
    Kb, Mb, Cb = (np.asarray(a.todense()) for a in (bridge.K, bridge.M, bridge.C))
    u, _ = _newmark_march(Mb, Cb, Kb, fb, np.zeros(bridge.ndof), np.zeros(bridge.ndof))
    w_mid = (bridge.operator([12.5], "deflection") @ u.T).ravel()

    # identical discretisations, different code (explicit inverse and state map vs a solve per
    # step): round-off only, which Newmark's difference formulas for the velocity and the
    # acceleration amplify (1e-11 seen on the forces, 1e-10 on the deflection); a modelling
    # slip (a load, a step or a start state off) shows at 1e-3 and more
    assert rel_diff(res.contact_force, lam) < 1e-9
    assert rel_diff(res.sensor("midspan").deflection, w_mid) < 1e-9
    assert rel_diff(res.vehicle_dofs[0][:, 0], z) < 1e-9
    # and the interaction it leaves out is visible: the coupled forces differ by > 0.1 %
    lag = simulate(case, coupling="lagrange")
    assert rel_diff(res.contact_force, lag.contact_force) > 1e-3


def test_every_method_is_exact_for_prescribed_moving_forces():
    """Nothing to iterate and nothing to interact: every method gives the Lagrange result."""
    case = make_case(
        vehicles=[
            {"model": moving_force(1e5), "speed": 20.0, "start": 0.0},
            {"model": moving_force(5e4), "speed": 15.0, "start": 25.0, "direction": -1},
        ],
        solver={"dt": 4e-3},
    )
    prep = prepare(case)
    ref = march(prep.system, "lagrange")
    for name in METHODS:
        res = march(prep.system, name)
        assert res.method == name
        assert rel_diff(res.q, ref.q) < 1e-11, name
        assert np.array_equal(res.contact_force, ref.contact_force), name


def test_banded_bridge_solver_gives_the_dense_result(monkeypatch):
    case = make_case(
        vehicles=[{"model": "3-axle-rigid", "speed": 20.0, "start": -8.0}],
        road=ISO_B,
        solver={"dt": 4e-3},
    )
    dense = {m: simulate(case, coupling=m) for m in ("iterative-history", "moving-force")}
    monkeypatch.setattr(vbi.bridge.solvers, "DENSE_LIMIT", 0)
    for m, d in dense.items():
        banded = simulate(case, coupling=m)
        assert banded.info["march_bridge_solver"] == "banded"
        assert rel_diff(banded.contact_force, d.contact_force) < 1e-10
        assert rel_diff(banded.sensor("midspan").deflection, d.sensor("midspan").deflection) < 1e-9


def test_history_iteration_reports_sweeps_and_fails_or_warns_on_nonconvergence():
    base = {
        "vehicles": [{"model": "2-axle-rigid", "speed": 20.0, "start": -5.0}],
        "road": ISO_B,
    }
    res = simulate(make_case(solver={"dt": 4e-3}, **base), coupling="iterative-history")
    assert res.info["march_sweeps"] >= 2
    assert res.summary()["iterations"] is None  # per-step semantics kept
    strict = make_case(solver={"dt": 4e-3, "tolerance": 1e-14, "max_iterations": 2}, **base)
    prep = prepare(strict)
    with pytest.raises(CouplingDidNotConverge, match="did not converge to 1e-14 in 2 sweeps"):
        march(prep.system, "iterative-history", tolerance=1e-14, max_iterations=2)
    lenient = make_case(
        solver={
            "dt": 4e-3,
            "tolerance": 1e-14,
            "max_iterations": 2,
            "on_nonconvergence": "warn",
        },
        **base,
    )
    res = simulate(lenient, coupling="iterative-history")
    assert any("did not converge" in w for w in res.warnings)
    assert "march_warnings" not in res.info


def test_history_iteration_refuses_rigid_contacts_and_diverges_on_very_stiff_ones():
    moving_mass = make_case(
        bridge=YANG_YAU,
        vehicles=[{"model": {"kind": "moving-mass", "mass": 5750.0}, "speed": 27.78, "start": 0}],
        solver={"dt": 4e-3},
    )
    with pytest.raises(InputError, match=r"solver\.coupling.*needs a tyre at every wheel"):
        simulate(moving_mass, coupling="iterative-history")
    # the moving-force method has no such limit: a moving mass on a rigid smooth road
    # presses with its weight
    res = simulate(moving_mass, coupling="moving-force")
    assert np.allclose(res.contact_force, 5750.0 * moving_mass.gravity, rtol=1e-12)
    # a contact 1000 x stiffer than a tyre: the sweeps cannot converge, clearly reported
    stiff = {"kind": "sprung-mass", "mass": 5750.0, "spring": {"k": 1e9, "c": 1e4}}
    prep = prepare(
        make_case(
            bridge=YANG_YAU,
            vehicles=[{"model": stiff, "speed": 27.78, "start": 0.0}],
            solver={"dt": 4e-3},
        )
    )
    with pytest.raises(CouplingDidNotConverge, match="tyres soft enough"):
        march(prep.system, "iterative-history", max_iterations=8)
