"""Unilateral contact (issue 17): wheels that leave the road fly and land again.

The reference is an independent event-driven integration of the same quarter car (sprung
mass on a suspension on an unsprung mass on a tyre) written here with ``solve_ivp``: in
contact the tyre pushes with λ = kt (r − zu) + ct (ṙ − żu); the wheel takes off when λ falls
to zero and lands when the law would be compressive again. The road is rigid: the bump lies
on the approach (no bridge under the wheel), or on the deck of a bridge a thousand times
stiffer and heavier than ss-25m.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from crossing import SS25, make_case
from scipy.integrate import solve_ivp

import vbi
from vbi.coupling import march
from vbi.coupling.errors import MethodNotApplicable
from vbi.coupling.lockstep import march_lockstep
from vbi.errors import InputError
from vbi.prepare import prepare
from vbi.simulate import simulate

ROOT = Path(__file__).resolve().parent.parent

# the library quarter car (vbi/vehicle/library/quarter-car.yaml)
MS, MU, KS, CS, KT, CT = 4500.0, 700.0, 4.0e5, 1.0e4, 1.75e6, 3.0e3
G = 9.81
SPEED = 20.0
#: a 50 mm cosine bump 1 m long: its crest falls away at h/2 (2πv/L)² ≈ 40 g
BUMP = {"at": -12.0, "length": 1.0, "height": 0.05}
STIFF = {**SS25, "section": {"E": 3.5e13, "I": 1.3901, "mass_per_length": 1.8358e7}}


def road(x, at=BUMP["at"]):
    a, L, h = at, BUMP["length"], BUMP["height"]
    s = np.clip((np.asarray(x) - a) / L, 0.0, 1.0)
    return 0.5 * h * (1.0 - np.cos(2 * np.pi * s)), 0.5 * h * (2 * np.pi / L) * np.sin(
        2 * np.pi * s
    ) * ((s > 0) & (s < 1))


def reference(x0: float, t_end: float, at: float = BUMP["at"]):
    """Event-driven quarter car: (take-off times, landing times, peak force, sampler)."""
    zu0 = -(MS + MU) * G / KT
    y = np.array([zu0 - MS * G / KS, zu0, 0.0, 0.0])  # zs, zu, żs, żu from rest

    def law(t, y):
        r, slope = road(x0 + SPEED * t, at)
        return KT * (r - y[1]) + CT * (SPEED * slope - y[3])

    def rhs(t, y, contact):
        fs = KS * (y[0] - y[1]) + CS * (y[2] - y[3])
        f = law(t, y) if contact else 0.0
        return [y[2], y[3], (-fs - MS * G) / MS, (fs - MU * G + f) / MU]

    take_offs, landings, pieces = [], [], []
    t, contact = 0.0, True
    while t < t_end:

        def event(t, y, contact):
            return law(t, y)

        event.terminal = True
        event.direction = -1 if contact else 1
        sol = solve_ivp(
            rhs,
            (t, t_end),
            y,
            args=(contact,),
            method="DOP853",
            rtol=1e-11,
            atol=1e-13,
            max_step=2e-4,
            events=event,
            dense_output=True,
        )
        pieces.append((sol.t[0], sol.t[-1], sol.sol, contact))
        if sol.status != 1:
            break
        t, y = sol.t_events[0][0], sol.y_events[0][0]
        (take_offs if contact else landings).append(t)
        contact = not contact

    def force(times):
        out = np.zeros_like(times)
        for a, b, f, on in pieces:
            inside = (times >= a) & (times <= b)
            if on and inside.any():
                out[inside] = [law(s, f(s)) for s in times[inside]]
        return np.maximum(out, 0.0)

    return take_offs, landings, force


def jump_case(dt, bridge=None, at=BUMP["at"], **solver):
    return make_case(
        bridge=bridge,
        vehicles=[{"model": "quarter-car", "speed": SPEED, "start": -20.0}],
        road={"profile": "bump", **BUMP, "at": at},
        solver={"dt": dt, **solver},
    )


def e_time(res, t):
    return res.t[np.argmin(np.abs(res.t - t))]


@pytest.mark.parametrize(
    ("where", "method"),
    [("approach", "lagrange"), ("stiff-deck", "lagrange"), ("approach", "moving-force")],
)
def test_quarter_car_jump_matches_the_event_driven_integration(where, method):
    dt = 1e-4
    at = -12.0 if where == "approach" else 6.0
    res = simulate(jump_case(dt, bridge=STIFF, at=at), coupling=method)
    t_on, t_off, force = reference(-20.0, 1.6, at)
    np.testing.assert_allclose(res.road_elevation[:, 0], road(res.wheel_x[:, 0], at)[0], atol=1e-15)
    if where == "stiff-deck":
        assert res.wheel_on_bridge[res.t == e_time(res, t_on[0]), 0].all()
    f = res.contact_force[:, 0]
    assert f.min() == 0.0  # no tension, ever
    spells = [e for e in res.lift_off if e.t_start > 0]
    assert len(t_on) == len(spells) >= 1 and len(t_off) >= len(spells)
    for e, up, down in zip(spells, t_on, t_off, strict=False):
        # the event lies in the step that first shows it: (t_k - dt, t_k], plus the phase
        # error of Newmark (O((ω dt)²) of the elapsed time: far below dt here)
        assert up <= e.t_start + 1e-9 and e.t_start - up < 1.05 * dt, (e.t_start, up)
        assert down <= e.landing + 1e-9 and e.landing - down < 1.05 * dt, (e.landing, down)
        assert e.distance == pytest.approx(SPEED * (e.landing - e.t_start))
    window = res.t <= 1.6
    ref = force(res.t[window])
    peak, ref_peak = f[window].max(), ref.max()
    assert peak == pytest.approx(ref_peak, rel=1e-4)  # observed 1e-6 at dt = 0.1 ms
    # the whole history: within the force change over one step of the sharpest rise
    assert np.abs(f[window] - ref).max() < np.abs(np.diff(ref)).max() * 1.5 + 1e-6 * ref_peak


def test_the_take_off_and_landing_times_converge_with_the_step():
    t_on, t_off, _ = reference(-20.0, 1.0)
    errors = []
    steps = np.array([4e-4, 2e-4, 1e-4, 5e-5])
    for dt in steps:
        e = next(e for e in simulate(jump_case(dt)).lift_off if e.t_start > 0)
        errors.append(abs(e.landing - t_off[0]) + abs(e.t_start - t_on[0]))
    rate = np.polyfit(np.log(steps), np.log(errors), 1)[0]
    assert rate > 0.8  # the events are located to within a step: first order


def test_energy_during_flight_changes_only_by_suspension_damping():
    dt = 1e-4
    res = simulate(jump_case(dt))
    z = res.vehicle_dofs[0]  # (n_t, 3, 2): body, axle
    f = res.contact_force[:, 0]
    spell = next(e for e in res.lift_off if e.t_start > 0)
    k0 = int(np.searchsorted(res.t, spell.t_start - 1e-12))
    k1 = int(np.searchsorted(res.t, spell.landing - 1e-12)) - 1
    assert k1 - k0 > 50 and (f[k0 : k1 + 1] == 0.0).all()
    zs, zu, vs, vu = z[:, 0, 0], z[:, 0, 1], z[:, 1, 0], z[:, 1, 1]
    energy = (
        0.5 * MS * vs**2 + 0.5 * MU * vu**2 + 0.5 * KS * (zs - zu) ** 2 + G * (MS * zs + MU * zu)
    )
    rel = (vs - vu)[k0 : k1 + 1]
    # average-acceleration Newmark: E₁ − E₀ = −Δt c v̄² exactly for a linear system
    dissipated = dt * CS * np.cumsum(((rel[1:] + rel[:-1]) / 2) ** 2)
    scale = MS * G * abs(zs[k0])
    np.testing.assert_allclose(
        energy[k0 + 1 : k1 + 1] - energy[k0], -dissipated, rtol=0, atol=1e-9 * scale
    )
    assert dissipated[-1] > 1e-3 * (energy[k0] - energy[k1:].min())  # damping does work
    # and the flight is free fall of the centre of mass: its acceleration is −g
    acc = (MS * z[k0 : k1 + 1, 2, 0] + MU * z[k0 : k1 + 1, 2, 1]) / (MS + MU)
    # (to the round-off of q̈ = a0 (q₁ − q₀) + …: a0 ε |z| with a0 = 4/Δt²)
    np.testing.assert_allclose(acc, -G, rtol=0, atol=4 / dt**2 * 1e-15)


def test_lockstep_runs_keep_their_own_active_sets():
    speeds = (20.0, 14.0, 26.0)
    preps = [
        prepare(
            make_case(
                vehicles=[{"model": "quarter-car", "speed": v, "start": -20.0}],
                road={"profile": "bump", **BUMP},
                solver={"dt": 2e-4},
            )
        )
        for v in speeds
    ]
    solos = [march(p.system, "lagrange") for p in preps]
    group = march_lockstep([p.system for p in preps])
    airborne = []
    for solo, lock in zip(solos, group, strict=True):
        # the two engines sum in different orders: round-off of the 51 kN static force
        scale = np.abs(solo.contact_force).max()
        np.testing.assert_allclose(
            lock.contact_force, solo.contact_force, rtol=1e-9, atol=1e-9 * scale
        )
        np.testing.assert_array_equal(lock.contact_force == 0.0, solo.contact_force == 0.0)
        for j, tol in enumerate((1e-9, 1e-9, 1e-6)):  # q̈ = a0 (q₁ − q₀) + …: amplified
            scale = np.abs(solo.state[:, j]).max()
            np.testing.assert_allclose(lock.state[:, j], solo.state[:, j], rtol=0, atol=tol * scale)
        airborne.append(int((solo.contact_force == 0.0).sum()))
    assert min(airborne) > 0 and len(set(airborne)) == 3  # each run flew its own way
    bilateral = march_lockstep([p.system for p in preps], unilateral=[True, False, True])
    np.testing.assert_array_equal(bilateral[0].contact_force, group[0].contact_force)
    assert bilateral[1].contact_force.min() < 0.0


def test_no_new_factorisation_when_a_wheel_flies():
    prep = prepare(jump_case(2e-4))
    flying = march(prep.system, "lagrange")
    glued = march(prep.system, "lagrange", contact="bilateral")
    assert flying.contact_force.min() == 0.0 and glued.contact_force.min() < 0.0
    assert flying.factorizations == glued.factorizations == 2


def test_the_iterative_coupling_flies_as_the_lagrange_one_on_a_flexible_bridge():
    case = jump_case(2e-4, bridge=SS25, at=6.0, tolerance=1e-10)
    lagrange = simulate(case)
    iterative = simulate(case, coupling="iterative")
    f = lagrange.contact_force[:, 0]
    assert f.min() == 0.0 and lagrange.lift_off[-1].on_bridge
    np.testing.assert_array_equal(iterative.contact_force[:, 0] == 0.0, f == 0.0)
    np.testing.assert_allclose(iterative.contact_force[:, 0], f, rtol=0, atol=1e-7 * f.max())
    mid = lagrange.sensors[0].deflection
    np.testing.assert_allclose(
        iterative.sensors[0].deflection, mid, rtol=0, atol=1e-7 * np.abs(mid).max()
    )


@pytest.mark.parametrize("method", ["iterative-history", "coupled"])
def test_methods_without_unilateral_contact_refuse_a_lift_off(method):
    case = jump_case(2e-4)
    with pytest.raises(InputError, match="supports bilateral contact only; a wheel lifts off"):
        simulate(case, coupling=method)
    with pytest.raises(MethodNotApplicable) as exc:
        march(prepare(case).system, method)
    assert exc.value.key_path == ("solver", "contact")
    glued = simulate(jump_case(2e-4, contact="bilateral"), coupling=method)
    lagrange = simulate(jump_case(2e-4, contact="bilateral"))
    np.testing.assert_allclose(glued.contact_force, lagrange.contact_force, rtol=0, atol=1e-3 * 3e4)


@pytest.mark.parametrize("name", sorted(p.name for p in (ROOT / "cases").glob("*.yaml")))
def test_bilateral_and_unilateral_are_identical_when_no_wheel_lifts_off(name):
    prep = prepare(vbi.load_case(str(ROOT / "cases" / name)))
    uni = march(prep.system, "lagrange", contact="unilateral")
    bi = march(prep.system, "lagrange", contact="bilateral")
    assert np.nanmin(bi.contact_force) > 0.0
    np.testing.assert_array_equal(uni.contact_force, bi.contact_force)
    np.testing.assert_array_equal(uni.state, bi.state)


def test_a_truck_on_a_class_h_road_never_pulls_the_bridge_up():
    over = ["vehicles[0].speed=30", "road.class=H"]
    path = str(ROOT / "cases" / "2-axle-truck-ss-25m.yaml")
    glued = simulate(vbi.load_case(path, [*over, "solver.contact=bilateral"]))
    flying = simulate(vbi.load_case(path, over))
    assert glued.contact_force.min() == pytest.approx(-1.779e6, rel=1e-3)
    assert glued.sensors[0].summary()["deflection"]["daf"] == pytest.approx(10.35, abs=0.01)
    assert flying.contact_force.min() == 0.0
    daf = flying.sensors[0].summary()["deflection"]["daf"]
    assert math.isfinite(daf) and abs(daf - 10.35) > 5
    assert any(w.startswith("airborne:") for w in flying.warnings)
    assert all(e.airborne for e in flying.lift_off)


def test_airborne_spells_are_in_the_results_file(tmp_path):
    from vbi.io.hdf5 import load_results, write_results

    res = simulate(jump_case(2e-4))
    out = tmp_path / "jump.h5"
    write_results(res, out)
    back = load_results(out)
    assert back.lift_off == res.lift_off and res.lift_off[-1].airborne
