"""Lockstep marching of runs that share their wheel geometry and differ in their roads: the
shared per-step operators (:mod:`vbi.coupling.lockstep_roads`) give every run its solo march."""

from __future__ import annotations

import numpy as np
import pytest
from crossing import SS25, make_case, moving_force

from vbi.coupling import march
from vbi.coupling.lockstep import march_lockstep
from vbi.coupling.lockstep_roads import RoadGroup, shares_geometry
from vbi.simulate import prepare

ISO_C = {"profile": "iso8608", "class": "C"}
MODAL = {"kind": "modal", "of": SS25, "modes": 12, "damping": {"ratio": 0.02}}
DAMPED = dict(SS25, damping={"ratio": 0.02})


def rel(a, b):
    return float(np.abs(np.asarray(a) - np.asarray(b)).max() / np.abs(np.asarray(b)).max())


def group(model, bridge=DAMPED, road=ISO_C, seeds=(1, 2, 3, 4), speed=22.0, start=-13.0, **solver):
    return [
        prepare(
            make_case(
                bridge=bridge,
                vehicles=[{"model": model, "speed": speed, "start": start}],
                road=road,
                solver={"dt": 2e-3, **solver},
            ),
            seed=k,
        )
        for k in seeds
    ]


def assert_close(a, e, rel=1e-12):
    """Nested summaries equal to ``rel`` (numbers; accelerations and shears, whose terms
    cancel, to 1e-10) or exactly (the rest)."""
    if isinstance(e, dict):
        assert a.keys() == e.keys()
        for k in e:
            loose = isinstance(k, str) and k.startswith(("acceleration", "shear"))
            assert_close(a[k], e[k], max(rel, 1e-10) if loose else rel)
    elif isinstance(e, float):
        assert a == pytest.approx(e, rel=rel, nan_ok=True)
    else:
        assert a == e


def check(preps, tol=1e-10, contact="unilateral"):
    systems = [p.system for p in preps]
    assert shares_geometry(systems)
    solo = [march(s, "lagrange", contact=contact) for s in systems]
    lock = march_lockstep(systems, unilateral=contact == "unilateral", chunk=37)
    for s, m in zip(solo, lock, strict=True):
        assert m.stats["lockstep"] == len(systems)
        assert rel(m.state[:, 0], s.state[:, 0]) < tol  # displacements, bridge and vehicles
        assert rel(m.contact_force, s.contact_force) < tol
    return solo, lock


@pytest.mark.parametrize("bridge", [DAMPED, MODAL], ids=["beam", "modal"])
def test_roads_group_equals_solo_runs(bridge):
    preps = group("5-axle-articulated", bridge)
    assert len({p.road.seed_entropy for p in preps}) == 4  # four roads, one geometry
    check(preps)


def test_modal_bridge_takes_the_diagonal_step():
    preps = group("2-axle-rigid", MODAL, seeds=(1, 2))
    g = RoadGroup([p.system for p in preps], np.ones(2, bool))
    assert g.db is not None and g.inverse is None  # K̂ and predictors diagonal: no products
    beam = RoadGroup([p.system for p in group("2-axle-rigid", seeds=(1, 2))], np.ones(2, bool))
    assert beam.db is None


def test_generalized_alpha_and_lift_off():
    # class E road at 30 m/s: wheels leave the road; the active sets are per run
    preps = group(
        "2-axle-rigid",
        road={"profile": "iso8608", "class": "E"},
        speed=30.0,
        start=-8.0,
        newmark="generalized-alpha",
        seeds=(5, 6, 7),
    )
    solo, _ = check(preps)
    flights = [(m.contact_force == 0.0).sum() for m in solo]
    assert max(flights) > 0 and len(set(flights)) > 1  # runs fly at different steps
    check(preps, contact="bilateral")


def test_rigid_contacts_and_moving_forces():
    # a rigid contact on a rough road amplifies round-off like an acceleration (solo runs
    # differ by 1e-9 under a 1e-15 change): a smooth road and the undamped bridge for it,
    # as in test_batch_lockstep (on the damped one a 20 t rigid mass bounces, chaotically)
    rigid = {"kind": "moving-mass", "mass": 20000.0}
    for model, road in ((rigid, {"profile": "smooth"}), (moving_force(1.0e5), ISO_C)):
        preps = group(model, SS25, road=road, speed=25.0, start=0.0, seeds=(1, 2))
        systems = [p.system for p in preps]
        solo = [march(s, "lagrange") for s in systems]
        lock = march_lockstep(systems)
        for s, m in zip(solo, lock, strict=True):
            assert rel(m.state[:, 0], s.state[:, 0]) < 1e-10
            assert rel(m.contact_force, s.contact_force) < 1e-9


def test_different_speeds_do_not_share_geometry():
    a = group("2-axle-rigid", seeds=(1,), speed=20.0)
    b = group("2-axle-rigid", seeds=(1,), speed=21.0)
    assert not shares_geometry([a[0].system, b[0].system])
    # runs at one speed share the arrays themselves (one geometry computed per speed)
    c = group("2-axle-rigid", seeds=(2, 3), speed=20.0)
    assert c[0].contact.w is c[1].contact.w is a[0].contact.w


@pytest.mark.parametrize("histories", [False, True])
def test_group_reducer_equals_solo_reductions(histories):
    """The reducer of a group that shares its wheel geometry (one product for all runs, one
    static reference) gives each run what its own reduction gives."""
    from vbi.quantities import COLUMNS
    from vbi.reduce import MarchRecord, Reducer
    from vbi.simulate import reduce_results

    preps = group("5-axle-articulated", seeds=(1, 2, 3))
    marches = march_lockstep([p.system for p in preps])
    reducer = Reducer(preps, histories=histories)
    assert reducer.tables[0] is reducer.tables[2]  # shared
    march_lockstep([p.system for p in preps], on_chunk=reducer, chunk=45)
    for b, (p, m) in enumerate(zip(preps, marches, strict=True)):
        r = reduce_results(p, m, "lagrange", 0.0)
        light = reducer.results(b, MarchRecord("lagrange", 2, info={"lockstep": 3}), 0.0)
        for key, *_ in COLUMNS:
            if key in r.sensors[0].histories:
                for s_light, s in zip(light.sensors, r.sensors, strict=True):
                    a, e = s_light.histories[key], s.histories[key]
                    if np.isnan(e).all():  # (strain without a fibre)
                        assert np.isnan(a).all()
                        continue
                    # (products summed in another order: accelerations and shears, whose
                    # terms cancel, agree to 1e-10 of their peak, the rest to 1e-12)
                    tol = 1e-10 if key.startswith(("acceleration", "shear")) else 1e-12
                    scale = np.nanmax(np.abs(e))
                    np.testing.assert_allclose(a, e, rtol=0, atol=tol * scale, err_msg=key)
        np.testing.assert_array_equal(light.contact_force, r.contact_force)
        a, s = light.summary(), r.summary()
        assert a["wheels"] == s["wheels"] and a["seeds"] == s["seeds"]
        assert_close(a["sensors"], s["sensors"])
        if histories:  # the envelopes: every point of the export mesh
            for key, q in r.envelope.quantities.items():
                np.testing.assert_allclose(
                    light.envelope.quantities[key].dynamic_max,
                    q.dynamic_max,
                    rtol=1e-12,
                    atol=1e-12 * np.abs(q.dynamic_max).max(),
                )
    # each run keeps its own static reference (copies: one run's NaNs are not another's)
    r0 = reducer.results(0, MarchRecord("lagrange", 2), 0.0)
    r1 = reducer.results(1, MarchRecord("lagrange", 2), 0.0)
    assert (
        r0.sensors[0].histories["deflection_static"]
        is not r1.sensors[0].histories["deflection_static"]
    )


def test_runs_with_their_own_vehicles_march_together():
    """Traffic events: trucks of one class scaled to other weights and spacings, at other
    speeds on other roads. One shape (DOFs, wheels), so one lockstep group with a vehicle
    block per run; each run equals its solo march."""
    from vbi.config import load_document
    from vbi.coupling.lockstep import shape_fingerprint, system_fingerprint
    from vbi.traffic.fleet import scaled_vehicle

    parent = load_document("5-axle-articulated", "vehicle").data
    trucks = [
        (None, None, 22.0),
        (3.2e5, np.array([0.12, 0.22, 0.22, 0.22, 0.22]), 27.0),
        (2.1e5, np.array([0.2, 0.25, 0.25, 0.15, 0.15]), 17.5),
    ]
    preps = []
    for k, (weight, shares, speed) in enumerate(trucks):
        model = scaled_vehicle(parent, weight, shares, None, f"t{k}")
        case = make_case(
            bridge=DAMPED,
            vehicles=[{"model": model, "speed": speed, "start": -18.0}],
            road=ISO_C,
            solver={"dt": 2e-3, "newmark": "generalized-alpha"},
        )
        preps.append(prepare(case, seed=k))
    systems = [p.system for p in preps]
    assert len({system_fingerprint(s) for s in systems}) == 3  # three vehicles
    assert len({shape_fingerprint(s) for s in systems}) == 1  # one shape
    assert len({len(s.contact.t) for s in systems}) == 3  # and three lengths (padding)
    solo = [march(s, "lagrange") for s in systems]
    lock = march_lockstep(systems, chunk=41)
    for s, m in zip(solo, lock, strict=True):
        assert rel(m.state[:, 0], s.state[:, 0]) < 1e-10
        assert rel(m.contact_force, s.contact_force) < 1e-10
