"""The plate deck (``kind: plate``): Bogner–Fox–Schmit elements against closed forms.

Simply supported rectangular plates have the modes sin(mπx/a) sin(nπy/b): the isotropic
frequencies ω_mn = π²(m²/a² + n²/b²)√(D/ρh), the orthotropic ones Huber's
ω_mn = π²/√(ρh) √(D_x (m/a)⁴ + 2H (m/a)²(n/b)² + D_y (n/b)⁴), H = D_1 + 2 D_xy, and the
deflection under a point load Navier's double series (Timoshenko & Woinowsky-Krieger 1959,
§29–30). The conforming cubic element converges in frequency at O(h⁴), asserted.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse.linalg as spla

from vbi.bridge.plate import build_plate
from vbi.bridge.protocol import Bridge, OffDeck
from vbi.input.plate import PlateSpec

A, B = 12.0, 8.0  # plate sides (m): x in [0, A], y in [-B/2, B/2]
E, T, NU, RHO = 3.0e10, 0.5, 0.2, 2400.0
D = E * T**3 / (12 * (1 - NU**2))
MASS = RHO * T


def plate(nx, ny, section=None, supports=("simple", "simple"), sides=("simple", "simple"), **kw):
    section = section or {"E": E, "thickness": T, "poisson": NU, "density": RHO}
    return build_plate(
        PlateSpec(
            kind="plate",
            spans=kw.pop("spans", [A]),
            width=B,
            supports=list(supports),
            sides=list(sides),
            elements_per_span=nx,
            elements_across=ny,
            section=section,
            **kw,
        )
    )


def closed_form_hz(n, Dx, Dy, H, mass):
    m, k = np.meshgrid(np.arange(1, 8), np.arange(1, 8), indexing="ij")
    a, b = m * np.pi / A, k * np.pi / B
    omega = np.sqrt((Dx * a**4 + 2 * H * a**2 * b**2 + Dy * b**4) / mass)
    return np.sort(omega.ravel())[:n] / (2 * np.pi)


def test_a_plate_conforms_to_the_protocol():
    assert isinstance(plate(4, 4), Bridge)


def test_simply_supported_isotropic_frequencies_converge_at_fourth_order():
    exact = closed_form_hz(6, D, D, D, MASS)
    # the isotropic closed form π²(m²/a² + n²/b²)√(D/ρh), written out for mode (1, 1)
    assert exact[0] == pytest.approx(np.pi / 2 * (1 / A**2 + 1 / B**2) * np.sqrt(D / MASS))
    sizes, errors = [], []
    for n in (4, 8, 16):
        f = plate(n, n).modes(6).frequencies_hz
        assert (f >= exact * (1 - 1e-12)).all()  # conforming: bounds from above
        sizes.append(A / n)
        errors.append(np.max(np.abs(f - exact) / exact))
    rate = np.polyfit(np.log(sizes), np.log(errors), 1)[0]
    assert 3.7 < rate < 4.3, (rate, errors)
    assert errors[-1] < 1e-4


def test_orthotropic_frequencies_follow_hubers_formula_at_fourth_order():
    Dx, Dy, D1, Dxy, mass = 4.0e9, 1.0e9, 0.2e9, 0.5e9, 1500.0
    section = {"D_x": Dx, "D_y": Dy, "D_xy": Dxy, "D_1": D1, "mass_per_area": mass}
    exact = closed_form_hz(6, Dx, Dy, D1 + 2 * Dxy, mass)
    sizes, errors = [], []
    for n in (4, 8, 16):
        f = plate(n, n, section).modes(6).frequencies_hz
        sizes.append(A / n)
        errors.append(np.max(np.abs(f - exact) / exact))
    rate = np.polyfit(np.log(sizes), np.log(errors), 1)[0]
    assert 3.7 < rate < 4.3, (rate, errors)
    assert errors[-1] < 1e-4


def navier_deflection(x0, y0, x, y, P, terms=801):
    """Navier's series of a simply supported plate (y from −B/2) under P (N) at (x0, y0)."""
    m = np.arange(1, terms + 1, dtype=float)[:, None]
    n = np.arange(1, terms + 1, dtype=float)[None, :]
    s = lambda k, u, L: np.sin(k * np.pi * u / L)  # noqa: E731
    yy0, yy = y0 + B / 2, y + B / 2
    num = s(m, x0, A) * s(n, yy0, B) * s(m, x, A) * s(n, yy, B)
    den = (m**2 / A**2 + n**2 / B**2) ** 2
    return 4 * P / (np.pi**4 * A * B * D) * (num / den).sum()


def static_deflection(bridge, load_at, read_at, P):
    rows = bridge.contact_rows(np.array([load_at]))
    f = np.zeros(bridge.ndof)
    np.add.at(f, rows.dofs[0], -P * rows.w[0])
    u = spla.spsolve(bridge.K.tocsc(), f)
    return (bridge.operator(np.array([read_at]), "deflection") @ u).item()


def test_central_deflection_under_a_point_load_converges_to_navier():
    P = 100e3
    exact = navier_deflection(A / 2, 0.0, A / 2, 0.0, P)
    # the series' own truncation: the tail beyond 801 terms is below 1e-6 of the sum
    assert exact == pytest.approx(navier_deflection(A / 2, 0, A / 2, 0, P, 1601), rel=1e-6)
    sizes, errors = [], []
    for n in (4, 8, 16, 32):
        w = static_deflection(plate(n, n), (A / 2, 0.0), (A / 2, 0.0), P)
        sizes.append(A / n)
        errors.append(abs(-w - exact) / exact)
    rate = np.polyfit(np.log(sizes), np.log(errors), 1)[0]
    assert 1.8 < rate < 2.4, (rate, errors)
    assert errors[-1] < 1e-3


def test_an_off_centre_load_read_elsewhere_matches_navier():
    P, load, read = 50e3, (3.0, 1.5), (7.0, -2.0)
    exact = navier_deflection(*load, *read, P)
    w = static_deflection(plate(24, 16), load, read, P)
    assert -w == pytest.approx(exact, rel=2e-4)


def test_plate_moments_converge_to_navier_away_from_the_load():
    """m_x, m_y from the element curvatures against the series' second derivatives: O(h²)."""
    P, load, read = 80e3, (A / 2, 0.0), (3.1, 1.9)
    m = np.arange(1, 400, dtype=float)[:, None]
    n = np.arange(1, 400, dtype=float)[None, :]
    am, bn = m * np.pi / A, n * np.pi / B
    yy0, yy = load[1] + B / 2, read[1] + B / 2
    coef = -4 * P / (A * B * D) * np.sin(am * load[0]) * np.sin(bn * yy0) / (am**2 + bn**2) ** 2
    base = np.sin(am * read[0]) * np.sin(bn * yy)
    w_xx = (-(am**2) * coef * base).sum()
    w_yy = (-(bn**2) * coef * base).sum()
    exact = np.array([D * (w_xx + NU * w_yy), D * (NU * w_xx + w_yy)])
    sizes, errors = [], []
    for nx in (8, 16, 32):
        b = plate(nx, 3 * nx // 4)
        rows = b.contact_rows(np.array([load]))
        f = np.zeros(b.ndof)
        np.add.at(f, rows.dofs[0], -P * rows.w[0])
        u = spla.spsolve(b.K.tocsc(), f)
        got = np.array([(b.operator(np.array([read]), q) @ u).item() for q in ("m_x", "m_y")])
        sizes.append(A / nx)
        errors.append(np.max(np.abs(got - exact) / np.abs(exact)))
    rate = np.polyfit(np.log(sizes), np.log(errors), 1)[0]
    assert rate > 1.8, (rate, errors)
    assert errors[-1] < 1e-2


def test_edges_and_interior_line_supports():
    # a plate simply supported on its two ends only, free sides, is a beam in cylindrical
    # bending: under a line load across midspan the deflection is uniform across (ν = 0)
    section = {"E": E, "thickness": T, "poisson": 0.0, "density": RHO}
    b = plate(16, 4, section, sides=("free", "free"))
    f1 = b.modes(1).frequencies_hz[0]
    EI, mu = E * T**3 / 12 * B, MASS * B  # ν = 0: the plate strip is the beam of the whole width
    assert f1 == pytest.approx(np.pi / (2 * A**2) * np.sqrt(EI / mu), rel=1e-5)
    # two equal spans continuous over an interior line support: the first mode is that of
    # one simply supported span (antisymmetric about the support)
    two = plate(16, 4, section, sides=("free", "free"), spans=[A, A], supports=["simple"] * 3)
    assert two.modes(1).frequencies_hz[0] == pytest.approx(f1, rel=1e-9)
    # a clamped end raises the frequency to the propped cantilever's (λ = 3.9266)
    clamped = plate(16, 4, section, supports=("fixed", "simple"), sides=("free", "free"))
    lam = 3.926602312
    expected = lam**2 / (2 * np.pi * A**2) * np.sqrt(EI / mu)
    assert clamped.modes(1).frequencies_hz[0] == pytest.approx(expected, rel=1e-5)


def test_points_off_the_plate_and_rigid_plates_are_refused():
    b = plate(4, 4)
    assert list(b.on_deck(np.array([[-1.0, 0.0], [6.0, 9.0]]))) == [False, True]
    with pytest.raises(OffDeck, match="off the plate's width"):
        b.contact_rows(np.array([[6.0, 9.0]]))
    with pytest.raises(ValueError, match="rigid body"):
        PlateSpec(
            kind="plate",
            spans=[A],
            width=B,
            supports=["simple", "free"],
            sides="free",
            section={"E": E, "thickness": T, "density": RHO},
        )


def modal_series_moving_force(t, xs, ys, y0, P, v, terms=60):
    """Deflection (m, up) at (xs, ys) of the undamped simply supported plate under a force P
    (N, down) moving along y = y0 from x = 0 at speed v (m/s): Σ φ_mn(xs, ys) q_mn(t) with
    q̈ + ω² q = −P φ_mn(vt, y0) from rest, q = F/(ω² − Ω²)(sin Ωt − Ω/ω sin ωt)."""
    m = np.arange(1, terms + 1, dtype=float)[:, None, None]
    n = np.arange(1, terms + 1, dtype=float)[None, :, None]
    am, bn = m * np.pi / A, n * np.pi / B
    scale = 2 / np.sqrt(MASS * A * B)
    omega = np.sqrt(D / MASS) * (am**2 + bn**2)
    big_omega = am * v
    force = -P * scale * np.sin(bn * (y0 + B / 2))
    tt = np.asarray(t)[None, None, :]
    q = (
        force
        / (omega**2 - big_omega**2)
        * (np.sin(big_omega * tt) - big_omega / omega * np.sin(omega * tt))
    )
    phi = scale * np.sin(am * xs) * np.sin(bn * (ys + B / 2))
    return (phi * q).sum(axis=(0, 1))


def test_a_moving_force_over_a_simply_supported_plate_matches_the_modal_series():
    from crossing import make_case, moving_force

    from vbi.simulate import simulate

    P, v, y0 = 100e3, 20.0, 1.0
    bridge = {
        "kind": "plate",
        "spans": [A],
        "width": B,
        "supports": ["simple", "simple"],
        "sides": ["simple", "simple"],
        "elements_per_span": 12,
        "elements_across": 6,
        "section": {"E": E, "thickness": T, "poisson": NU, "density": RHO},
    }
    force = moving_force(P)
    case = make_case(
        bridge=bridge,
        vehicles=[{"model": force, "speed": v, "start": 0.0, "y": y0}],
        solver={"dt": 2.5e-4},
        output={"sensors": [{"name": "mid", "x": A / 2}]},
    )
    r = simulate(case)
    on = r.t <= A / v
    exact = modal_series_moving_force(r.t[on], A / 2, 0.0, y0, P, v)
    got = r.sensor("mid").deflection[on]
    error = np.abs(got - exact).max() / np.abs(exact).max()
    assert error < 2e-3, error  # Newmark's O(dt²) phase error dominates (0.12 %)


def test_mode_types_name_the_closed_form_half_waves():
    from vbi.bridge.mode_types import mode_types

    b = plate(12, 8)
    modes = b.modes(6)
    m, n = np.meshgrid(np.arange(1, 8), np.arange(1, 8), indexing="ij")
    omega = (m / A) ** 2 + (n / B) ** 2
    order = np.argsort(omega.ravel())[:6]
    expected = [
        f"{'bending' if k % 2 else 'torsion'} {j},{k}"
        for j, k in zip(m.ravel()[order], n.ravel()[order], strict=True)
    ]
    assert mode_types(b, modes.shapes) == expected
