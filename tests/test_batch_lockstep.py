"""Lockstep marching equals marching each run alone (#8)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from crossing import SS25, make_case, moving_force

from vbi.coupling import march
from vbi.coupling.lockstep import march_lockstep, system_fingerprint
from vbi.simulate import prepare, reduce_results

ISO_B = {"profile": "iso8608", "class": "B", "seed": 11}


def rel(a, b):
    return float(np.abs(np.asarray(a) - np.asarray(b)).max() / np.abs(np.asarray(b)).max())


def prepared(model, speeds, start, road=ISO_B, dt=2e-3, every=1):
    return [
        prepare(
            make_case(
                vehicles=[{"model": model, "speed": v, "start": start}],
                road=road,
                solver={"dt": dt},
                output={
                    "sensors": [{"name": "mid", "x": 12.5}, {"name": "q", "x": 6.25}],
                    "every": every,
                },
            ),
            seed=k,
        )
        for k, v in enumerate(speeds)
    ]


def reduced(preps, marches):
    return [reduce_results(p, m, "lagrange", 0.0) for p, m in zip(preps, marches, strict=True)]


def test_lockstep_equals_solo_runs_of_different_lengths_and_roads():
    # five speeds: five lengths (padding), five road seeds; 13 DOFs per truck, 5 wheels
    preps = prepared("5-axle-articulated", [12.0, 17.5, 22.0, 26.0, 31.0], -13.0)
    assert len({len(p.contact.t) for p in preps}) == 5
    solo = reduced(preps, [march(p.system, "lagrange") for p in preps])
    batch = reduced(preps, march_lockstep([p.system for p in preps]))
    for s, b in zip(solo, batch, strict=True):
        assert b.t.shape == s.t.shape
        # round-off only: the products are the same, summed in another order
        for name in ("mid", "q"):
            for quantity in ("deflection", "moment", "rotation"):
                assert (
                    rel(getattr(b.sensor(name), quantity), getattr(s.sensor(name), quantity))
                    < 1e-10
                )
            for key in ("deflection", "moment"):
                assert b.summary()["sensors"][name][key]["daf"] == pytest.approx(
                    s.summary()["sensors"][name][key]["daf"], rel=1e-10
                )
        assert rel(b.contact_force, s.contact_force) < 1e-10
        assert rel(b.vehicle_dofs[0][:, 0], s.vehicle_dofs[0][:, 0]) < 1e-10


def self_sensitivity(prep, getter) -> float:
    """How much a quantity of a solo run moves when the contact weights change by 1e-15
    (relative): the round-off conditioning of the march itself."""
    solo = reduce_results(prep, march(prep.system, "lagrange"), "lagrange", 0.0)
    c = prep.system.contact
    nudged = dataclasses.replace(prep.system, contact=dataclasses.replace(c, w=c.w * (1 + 1e-15)))
    moved = reduce_results(prep, march(nudged, "lagrange"), "lagrange", 0.0)
    return rel(getter(moved), getter(solo))


def test_accelerations_agree_to_the_conditioning_of_the_march_itself():
    """Bridge accelerations (and shear) amplify round-off: average-acceleration Newmark keeps
    the spurious high-mode accelerations that a 1e-15 change of the input alone produces. The
    lockstep run must agree with the solo run as closely as the solo run agrees with itself
    under such a perturbation (a factor 10 of margin)."""
    (p,) = prepared("5-axle-articulated", [22.0], -13.0)
    solo = reduce_results(p, march(p.system, "lagrange"), "lagrange", 0.0)
    others = prepared("5-axle-articulated", [14.0, 30.0], -13.0)
    marches = march_lockstep([p.system] + [q.system for q in others])
    lock = reduce_results(p, marches[0], "lagrange", 0.0)
    for quantity in ("acceleration", "shear"):

        def get(r, q=quantity):
            return getattr(r.sensor("mid"), q)

        floor = self_sensitivity(p, get)
        assert floor > 1e-13  # the march really is this sensitive
        assert rel(get(lock), get(solo)) < 10 * floor


def test_lockstep_with_rigid_contacts_and_moving_forces():
    # moving mass: rigid contact (1/D = 0, λ a multiplier); moving force: λ prescribed, nv = 0
    rigid = {"kind": "moving-mass", "mass": 20000.0}
    for model in (rigid, moving_force(1.0e5)):
        preps = prepared(model, [15.0, 25.0, 35.0], 0.0, road={"profile": "smooth"})
        solo = reduced(preps, [march(p.system, "lagrange") for p in preps])
        batch = reduced(preps, march_lockstep([p.system for p in preps]))
        for p, s, b in zip(preps, solo, batch, strict=True):
            assert rel(b.sensor("mid").deflection, s.sensor("mid").deflection) < 1e-10
            assert rel(b.sensor("mid").moment, s.sensor("mid").moment) < 1e-10
            # a rigid contact's multiplier oscillates step to step like an acceleration
            floor = (
                1e-10 if model is not rigid else 10 * self_sensitivity(p, lambda r: r.contact_force)
            )
            assert rel(b.contact_force, s.contact_force) < floor


def test_chunk_sink_sees_the_same_histories():
    preps = prepared("2-axle-rigid", [15.0, 25.0], -8.0)
    full = march_lockstep([p.system for p in preps])
    seen = [np.empty_like(m.state) for m in full]

    def sink(lo, states, forces):
        for b, out in enumerate(seen):
            top = min(len(out), lo + len(states))
            if top > lo:
                out[lo:top] = states[: top - lo, b]

    work = march_lockstep([p.system for p in preps], on_chunk=sink, chunk=50)
    assert (work.factorizations, work.solves) == (2, 2)  # bridge and vehicles, once a group
    for m, s in zip(full, seen, strict=True):
        np.testing.assert_array_equal(s, m.state)


def test_systems_that_differ_in_their_blocks_are_refused():
    a = prepared("5-axle-articulated", [20.0], -13.0)[0]
    b = prepare(
        make_case(
            bridge=dict(SS25, elements_per_span=20),
            vehicles=[{"model": "5-axle-articulated", "speed": 20.0, "start": -13.0}],
            solver={"dt": 2e-3},
        )
    )
    assert system_fingerprint(a.system) != system_fingerprint(b.system)
    with pytest.raises(ValueError, match="cannot march in lockstep"):
        march_lockstep([a.system, b.system])


@pytest.mark.parametrize(("histories", "every"), [(False, 1), (True, 1), (True, 3)])
def test_chunked_reducer_equals_the_reduction_of_whole_marches(histories, every):
    """One reducer: fed chunk by chunk during a lockstep march it gives what a solo
    reduction of the kept histories gives (a solo run is a group of one)."""
    from vbi.quantities import COLUMNS
    from vbi.reduce import MarchRecord, Reducer

    preps = prepared("5-axle-articulated", [12.0, 21.0, 33.0], -13.0, every=every)
    full = reduced(preps, march_lockstep([p.system for p in preps]))
    reducer = Reducer(preps, histories=histories)
    march_lockstep([p.system for p in preps], on_chunk=reducer, chunk=40)
    for b, r in enumerate(full):
        light = reducer.results(b, MarchRecord("lagrange", 2, info={"lockstep": 3}), 0.0)
        for name in ("mid", "q"):  # the same march and operators: equal to the last bit
            assert light.sensor(name).histories.keys() == r.sensor(name).histories.keys()
            for key, *_ in COLUMNS:
                if key not in r.sensor(name).histories:
                    continue  # not offered by the beam (plate moments)
                np.testing.assert_array_equal(
                    getattr(light.sensor(name), key), getattr(r.sensor(name), key)
                )
        np.testing.assert_array_equal(light.contact_force, r.contact_force)
        if histories:
            assert len(light.t_out) == len(r.t[::every])
            np.testing.assert_array_equal(light.bridge_dofs, r.bridge_dofs)
            np.testing.assert_array_equal(light.node_deflection, r.node_deflection)
            for a, v in zip(light.vehicle_dofs, r.vehicle_dofs, strict=True):
                np.testing.assert_array_equal(a, v)
        else:
            assert light.bridge_dofs.shape == (0, r.bridge_dofs.shape[1])
        a, s = light.summary(), r.summary()
        assert a["wheels"] == s["wheels"] and a["lift_off"] == s["lift_off"]
        assert a["warnings"] == s["warnings"] and a["seeds"] == s["seeds"]
        assert a["sensors"] == s["sensors"]


def test_case_builder_validates_like_case_from_document():
    from vbi.batch.cases import CaseBuilder
    from vbi.case import case_from_document
    from vbi.config import Document, load_document
    from vbi.errors import InputError

    data = {
        "name": "c",
        "bridge": load_document("ss-25m", "bridge").data,
        "vehicles": [
            {
                "model": load_document("5-axle-articulated", "vehicle").data,
                "speed": 20.0,
                "start": -13.0,
            }
        ],
        "road": ISO_B,
        "solver": {"dt": 1e-3},
    }
    builder = CaseBuilder()
    a, b = builder.build(data, "<s>", None), case_from_document(Document(data, "<s>"))
    for field in ("name", "bridge", "road", "gravity", "solver", "output"):
        assert getattr(a, field) == getattr(b, field)
    assert [v.spec for v in a.vehicles] == [v.spec for v in b.vehicles]
    assert builder.build(dict(data, name="d"), "<s>", None).bridge is a.bridge  # shared
    bad = dict(data, vehicles=[dict(data["vehicles"][0], speed=-1.0)])
    with pytest.raises(InputError) as info:
        builder.build(bad, "<s>", None)
    assert "<s>: vehicles[0].speed: must be > 0 m/s, got -1.0" in str(info.value).splitlines()
