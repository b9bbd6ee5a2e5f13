"""The grillage deck (``kind: grillage``) against the beam model and closed forms.

One girder alone is the beam model (same Hermite elements, its twist uncoupled): frequencies
and a crossing agree to round-off. Torsion of a girder on fork supports has the frequencies
ω_n = (nπ/L)√(GJ/I_t) (linear elements: O(h²), asserted). Two girders joined by one midspan
diaphragm under a load on one girder are, by exact nodal statics, four springs and a beam: the
girders' midspan bending stiffness 48EI/L³ and twist stiffness 4GJ/L, and the diaphragm's
Hermite beam between them, solved independently here.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse.linalg as spla
from crossing import make_case

from vbi.bridge.grillage import build_grillage
from vbi.bridge.protocol import Bridge
from vbi.input.grillage import GrillageSpec
from vbi.simulate import simulate

L, E, I, MU = 25.0, 3.5e10, 1.3901, 18358.0
G, J, IT = 1.4e10, 0.8, 3.0e4  # Pa, m^4, kg m^2/m


def girder(y, **kw):
    return {"y": y, "E": E, "I": I, "G": G, "J": J, "mass_per_length": MU, **kw}


def grillage(girders, n=20, **kw) -> GrillageSpec:
    return GrillageSpec(
        kind="grillage",
        spans=kw.pop("spans", [L]),
        supports=kw.pop("supports", ["pinned", "pinned"]),
        elements_per_span=n,
        girders=girders,
        **kw,
    )


def test_a_grillage_conforms_to_the_protocol():
    assert isinstance(build_grillage(grillage([girder(0.0)])), Bridge)


def test_one_girder_alone_has_the_beams_frequencies():
    from vbi.bridge.model import build_bridge
    from vbi.input import BeamSpec

    beam = build_bridge(
        BeamSpec(
            spans=[L],
            supports=["pinned", "pinned"],
            elements_per_span=20,
            section={"E": E, "I": I, "mass_per_length": MU},
        )
    )
    one = build_grillage(grillage([girder(0.0, torsion_mass=0.0)]))
    np.testing.assert_allclose(one.modes(6).frequencies_hz, beam.modes(6).frequencies_hz, rtol=1e-9)


def test_one_girder_alone_crosses_like_the_beam():
    beam = {
        "spans": [L],
        "supports": ["pinned", "pinned"],
        "elements_per_span": 20,
        "section": {"E": E, "I": I, "mass_per_length": MU},
        "damping": {"ratio": 0.02},
    }
    grill = {
        "kind": "grillage",
        "spans": [L],
        "supports": ["pinned", "pinned"],
        "elements_per_span": 20,
        "girders": [girder(0.0)],
        "damping": {"ratio": 0.02},
    }
    vehicles = [{"model": "2-axle-rigid", "speed": 25.0, "start": -5.0}]
    out = {"sensors": [{"name": "mid", "x": L / 2}, {"name": "q", "x": 6.25}]}
    a = simulate(make_case(bridge=beam, vehicles=vehicles, solver={"dt": 2e-3}, output=out))
    b = simulate(make_case(bridge=grill, vehicles=vehicles, solver={"dt": 2e-3}, output=out))
    for name in ("mid", "q"):
        for key in ("deflection", "acceleration", "deflection_static"):
            x, y = getattr(a.sensor(name), key), getattr(b.sensor(name), key)
            assert np.abs(x - y).max() <= 1e-9 * np.abs(x).max(), (name, key)
    np.testing.assert_allclose(b.contact_force, a.contact_force, rtol=1e-9, atol=1e-6)


def test_torsional_frequencies_of_a_girder_on_forks_converge_at_second_order():
    exact = np.arange(1, 4) * np.pi / L * np.sqrt(G * J / IT) / (2 * np.pi)
    sizes, errors = [], []
    for n in (10, 20, 40):
        b = build_grillage(grillage([girder(0.0, torsion_mass=IT)], n))
        modes = b.modes(12)
        twist = np.array([name.startswith("theta_x") for name in b.dof_names])
        share = (modes.shapes[twist] ** 2).sum(axis=0) / (modes.shapes**2).sum(axis=0)
        f = modes.frequencies_hz[share > 0.99][:3]
        assert (f >= exact * (1 - 1e-12)).all()
        sizes.append(L / n)
        errors.append(np.max(np.abs(f - exact) / exact))
    rate = np.polyfit(np.log(sizes), np.log(errors), 1)[0]
    assert 1.9 < rate < 2.1, (rate, errors)


def beam_stiffness(EI, h):
    """The Hermite beam's stiffness on (w1, slope1, w2, slope2), written out."""
    return (
        EI
        / h**3
        * np.array(
            [
                [12, 6 * h, -12, 6 * h],
                [6 * h, 4 * h**2, -6 * h, 2 * h**2],
                [-12, -6 * h, 12, -6 * h],
                [6 * h, 2 * h**2, -6 * h, 4 * h**2],
            ]
        )
    )


def static(bridge, load_at, P):
    rows = bridge.contact_rows(np.array([load_at]))
    f = np.zeros(bridge.ndof)
    np.add.at(f, rows.dofs[0], -P * rows.w[0])
    return spla.spsolve(bridge.K.tocsc(), f)


def test_two_girders_and_a_midspan_diaphragm_share_a_load_as_the_stiffness_method():
    s, P = 3.5, 100e3
    spec = grillage(
        [girder(-s / 2), girder(s / 2)],
        12,
        diaphragms={"stations": [L / 2], "E": E, "I": 0.02},
    )
    b = build_grillage(spec)
    u = static(b, (L / 2, -s / 2), P)  # on girder 1 at midspan
    # independently: (w1, ψ1, w2, ψ2) with the girders as springs and the diaphragm a beam
    kb, kt = 48 * E * I / L**3, 4 * G * J / L
    K = beam_stiffness(0.02 * E, s) + np.diag([kb, kt, kb, kt])
    w1, _, w2, _ = np.linalg.solve(K, [-P, 0.0, 0.0, 0.0])
    pts = np.array([[L / 2, -s / 2], [L / 2, s / 2]])
    got = b.operator(pts, "deflection") @ u
    np.testing.assert_allclose(got, [w1, w2], rtol=1e-10)
    # each girder's moment is its share of the load times L/4 (sagging)
    moments = b.operator(pts, "moment") @ u
    np.testing.assert_allclose(moments, -kb * np.array([w1, w2]) * L / 4, rtol=1e-9)
    assert moments.sum() == pytest.approx(P * L / 4, rel=1e-9)


def test_a_symmetric_four_girder_deck_shares_a_central_load_symmetrically():
    y = np.array([-4.5, -1.5, 1.5, 4.5])
    spec = grillage(
        [girder(v) for v in y], 16, slab={"E": E, "G": G / 2, "I": 0.25**3 / 12, "J": 0.25**3 / 6}
    )
    b = build_grillage(spec)
    u = static(b, (L / 2, 0.0), 200e3)
    pts = np.column_stack([np.full(4, L / 2), y])
    m = b.operator(pts, "moment") @ u
    np.testing.assert_allclose(m, m[::-1], rtol=1e-10)
    assert m[1] > m[0] > 0
    # statics of the section just beside midspan, which cuts girders only: Σ M_g = P L / 4
    assert m.sum() == pytest.approx(200e3 * L / 4, rel=1e-9)


def test_a_grillage_that_can_twist_freely_is_refused():
    from vbi.bridge.grillage import grillage_problems

    spec = grillage([girder(0.0, J=0.0, G=0.0)], supports=[{"vertical": 1e9}, "pinned"])
    ((key, message),) = grillage_problems(spec)
    assert key == ("supports",) and "mechanism" in message
