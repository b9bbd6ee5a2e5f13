"""Generalised-α (Chung & Hulbert 1993) and HHT-α (Hilber, Hughes & Taylor 1977) as
Newmark-family schemes (#17).

- the single-DOF amplification matrix of vbi's coefficients (effective matrix, predictor
  blocks, Newmark update) equals the one built here from the scheme's defining equations, and
  its spectral radius tends to ρ∞ as Ω = ωΔt → ∞ (HHT: (1 − α)/(1 + α)), equals 1 at every Ω
  for ρ∞ = 1, and never exceeds 1 (unconditional stability);
- second-order accuracy against the exact solution of a damped, forced oscillator;
- on a crossing: factor once in the Lagrange method, Lagrange = coupled = iterative (=
  moving force with prescribed forces) for each scheme, lockstep = solo, and convergence to
  the average-acceleration answer at second order as Δt → 0;
- the stability check accepts the schemes at any Δt; the case keys and their errors.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from crossing import SS25, make_case, moving_force

from vbi.coupling import METHODS, march
from vbi.coupling.history import newmark_march
from vbi.coupling.lockstep import march_lockstep
from vbi.errors import InputError
from vbi.integrate import (
    NEWMARK_PRESETS,
    NewmarkCoefficients,
    NewmarkParameters,
    generalized_alpha,
    hht_alpha,
)
from vbi.prepare import prepare
from vbi.simulate import simulate

SCHEMES = {
    "generalized-alpha 0.8": generalized_alpha(0.8),
    "generalized-alpha 0.3": generalized_alpha(0.3),
    "generalized-alpha 0": generalized_alpha(0.0),
    "hht-alpha 0.05": hht_alpha(0.05),
    "hht-alpha 1/3": hht_alpha(1.0 / 3.0),
}


def reference_step_matrices(p: NewmarkParameters, m: float, c: float, k: float, dt: float):
    """L x₁ = R x₀ + f-terms for x = (u, v, a), from the defining equations of the scheme:
    the Newmark updates of u and v and equilibrium at the α-points (no vbi algebra)."""
    g, b, am, af = p.gamma, p.beta, p.alpha_m, p.alpha_f
    L = np.array(
        [
            [1.0, 0.0, -b * dt**2],
            [0.0, 1.0, -g * dt],
            [(1 - af) * k, (1 - af) * c, (1 - am) * m],
        ]
    )
    R = np.array(
        [
            [1.0, dt, (0.5 - b) * dt**2],
            [0.0, 1.0, (1 - g) * dt],
            [-af * k, -af * c, -am * m],
        ]
    )
    load = np.array([0.0, 0.0, 1.0])  # times (1 − αf) f₁ + αf f₀
    return L, R, load


def reference_amplification(p, omega, dt):
    L, R, _ = reference_step_matrices(p, 1.0, 0.0, omega**2, dt)
    return np.linalg.solve(L, R)


def vbi_amplification(p, omega, dt):
    """The same map from vbi's coefficients: u₁ = K̂⁻¹ Σ P_j x_j, then the Newmark update."""
    nm = NewmarkCoefficients.of(p, dt)
    M, C, K = np.eye(1), np.zeros((1, 1)), np.eye(1) * omega**2
    khat = nm.effective(M, C, K)
    row_u = np.hstack([np.linalg.solve(khat, P) for P in nm.blocks(M, C, K)])[0]
    A = np.zeros((3, 3))
    A[0] = row_u
    for j in range(3):
        x0 = np.eye(3)[j]
        v1, a1 = nm.update(row_u[j], x0[0], x0[1], x0[2])
        A[1, j], A[2, j] = v1, a1
    return A


def spectral_radius(A):
    return float(np.abs(np.linalg.eigvals(A)).max())


@pytest.mark.parametrize("name", SCHEMES)
def test_vbi_coefficients_give_the_scheme_amplification_matrix(name):
    p = SCHEMES[name]
    for big_omega in (0.01, 0.3, 1.0, 3.0, 30.0, 1e4):
        ref = reference_amplification(p, big_omega, 1.0)
        got = vbi_amplification(p, big_omega, 1.0)
        assert np.abs(got - ref).max() <= 1e-12 * max(1.0, np.abs(ref).max()), (name, big_omega)


@pytest.mark.parametrize("name", SCHEMES)
def test_spectral_radius_tends_to_rho_inf_and_never_exceeds_one(name):
    p = SCHEMES[name]
    omegas = np.logspace(-3, 6, 200)
    rho = np.array([spectral_radius(vbi_amplification(p, w, 1.0)) for w in omegas])
    assert (rho <= 1.0 + 1e-12).all()  # unconditionally stable
    # Ω → ∞: the characteristic polynomial tends to (λ + ρ∞)² (λ + αf/(1 − αf)), whose roots
    # are −ρ∞ (twice) and the spurious −αf/(1 − αf) (Chung–Hulbert: = −ρ∞ as well; HHT:
    # smaller); the coefficients converge as 1/Ω², the (multiple) roots as their cube root
    spurious = p.alpha_f / (1 - p.alpha_f)
    limit = np.poly([-p.rho_inf, -p.rho_inf, -spurious])
    assert np.abs(np.poly(vbi_amplification(p, 1e6, 1.0)) - limit).max() < 1e-9
    assert rho[-1] == pytest.approx(p.rho_inf, abs=2e-4)  # Ω = 1e6
    if p.alpha_m:  # Chung–Hulbert's choice makes the three roots coincide
        assert spurious == pytest.approx(p.rho_inf, abs=1e-15)
    assert rho[0] == pytest.approx(1.0, abs=1e-8)  # the low modes are not damped
    # the damping grows with Ω (monotone decrease of ρ, to round-off)
    assert (np.diff(rho) <= 1e-9).all()


@pytest.mark.parametrize("name", SCHEMES)
def test_the_low_modes_are_damped_at_third_order(name):
    """The algorithmic damping ratio ξ̄ = −ln|λ| / arg λ of the principal roots grows as Ω³ at
    low Ω (Chung & Hulbert 1993): halving Ω divides it by 8; average acceleration has none."""
    p = SCHEMES[name]

    def xi(big_omega):
        lam = np.linalg.eigvals(vbi_amplification(p, big_omega, 1.0))
        lam = lam[np.abs(lam.imag) > 0][0]
        return -np.log(abs(lam)) / abs(np.angle(lam))

    assert xi(0.04) / xi(0.02) == pytest.approx(8.0, rel=0.02)
    assert 0.0 < xi(0.1) < 1e-3  # under 0.1 % of critical at 60 steps per period


def test_hht_rho_inf_is_its_closed_form_and_rho_inf_one_is_undamped():
    for alpha in (0.0, 0.05, 0.1, 0.2, 1.0 / 3.0):
        p = hht_alpha(alpha)
        assert p.rho_inf == pytest.approx((1 - alpha) / (1 + alpha), rel=1e-15)
        assert spectral_radius(vbi_amplification(p, 1e6, 1.0)) == pytest.approx(
            (1 - alpha) / (1 + alpha), abs=2e-4
        )
        assert hht_alpha(rho_inf=p.rho_inf).alpha_f == pytest.approx(alpha, abs=1e-15)
    for p in (generalized_alpha(1.0), hht_alpha(0.0), NEWMARK_PRESETS["average-acceleration"]):
        for big_omega in np.logspace(-3, 6, 60):
            assert spectral_radius(vbi_amplification(p, big_omega, 1.0)) == pytest.approx(
                1.0, abs=1e-9
            )
    # Chung–Hulbert at ρ∞ = ½ has αm = 0: it is HHT with α = ⅓
    assert generalized_alpha(0.5).alpha_m == pytest.approx(0.0, abs=1e-15)
    assert generalized_alpha(0.5).alpha_f == pytest.approx(1.0 / 3.0)
    # Chung–Hulbert's parameters: γ = ½ − αm + αf, β = ¼ (1 − αm + αf)²
    for rho in (0.0, 0.5, 0.8, 1.0):
        p = generalized_alpha(rho)
        assert p.alpha_m == pytest.approx((2 * rho - 1) / (rho + 1))
        assert p.alpha_f == pytest.approx(rho / (rho + 1))
        assert p.gamma == pytest.approx(0.5 - p.alpha_m + p.alpha_f)
        assert p.beta == pytest.approx(0.25 * (1 - p.alpha_m + p.alpha_f) ** 2)


def _exact_sdof(m, c, k, F, w, t):
    """u(t) of m ü + c u̇ + k u = F sin(w t) from rest (closed form)."""
    wn = math.sqrt(k / m)
    xi = c / (2 * math.sqrt(k * m))
    wd = wn * math.sqrt(1 - xi**2)
    den = (k - m * w**2) ** 2 + (c * w) ** 2
    A = F * (k - m * w**2) / den  # particular: A sin + B cos
    B = -F * c * w / den
    # homogeneous e^{−ξωn t}(C1 cos ωd t + C2 sin ωd t) with u(0) = 0, u̇(0) = 0
    C1 = -B
    C2 = (xi * wn * C1 - A * w) / wd
    decay = np.exp(-xi * wn * t)
    return (
        A * np.sin(w * t) + B * np.cos(w * t) + decay * (C1 * np.cos(wd * t) + C2 * np.sin(wd * t))
    )


def _vbi_sdof(p, m, c, k, F, w, T, n):
    """March the oscillator with vbi's coefficients and :func:`newmark_march`."""
    dt = T / n
    nm = NewmarkCoefficients.of(p, dt)
    M, C, K = (np.array([[v]]) for v in (m, c, k))
    khat = nm.effective(M, C, K)
    free = np.hstack([np.linalg.solve(khat, P) for P in nm.blocks(M, C, K)])
    t = np.linspace(0.0, T, n + 1)
    f = F * np.sin(w * t)
    load = f.copy()
    load[1:] += nm.load_blend * f[:-1]  # f₁ + r f₀
    forced = (load / khat[0, 0])[:, None]
    state = newmark_march(free, forced, np.array([[0.0], [0.0], [0.0]]), nm)
    return t, state[:, 0, 0]


@pytest.mark.parametrize("name", SCHEMES)
def test_second_order_on_a_damped_forced_oscillator(name):
    p = SCHEMES[name]
    m, c, k, F, w, T = 2.0, 0.8, 200.0, 5.0, 7.0, 3.0
    errors = []
    ns = np.array([200, 400, 800, 1600])
    for n in ns:
        t, u = _vbi_sdof(p, m, c, k, F, w, T, n)
        errors.append(np.abs(u - _exact_sdof(m, c, k, F, w, t)).max())
    order = -np.polyfit(np.log(ns), np.log(errors), 1)[0]
    assert 1.95 < order < 2.05, (name, order, errors)


# --- on a crossing -------------------------------------------------------------------------

TRUCK = [{"model": "5-axle-articulated", "speed": 25.0, "start": -10.0}]
#: ss-25m with 3 % damping and a coarser mesh (the coupled method factors every step)
DAMPED = dict(SS25, elements_per_span=16, damping={"ratio": 0.03})
ISO_B = {"profile": "iso8608", "class": "B", "seed": 11}


def rel_diff(a, b):
    return np.abs(a - b).max() / np.abs(b).max()


@pytest.fixture(scope="module", params=["generalized-alpha", "hht-alpha"])
def crossing(request):
    newmark = {"generalized-alpha": "generalized-alpha", "hht-alpha": {"scheme": "hht-alpha",
               "alpha": 0.2}}[request.param]  # fmt: skip
    case = make_case(
        bridge=DAMPED, vehicles=TRUCK, road=ISO_B, solver={"dt": 5e-3, "newmark": newmark}
    )
    prep = prepare(case)
    return prep, march(prep.system, "lagrange")


def test_lagrange_factors_once_with_the_alpha_schemes(crossing):
    prep, ref = crossing
    assert prep.system.newmark.blended
    assert ref.factorizations == 2  # bridge and vehicles, whatever the number of steps
    assert len(ref.t) > 300


def test_the_coupling_methods_agree_with_the_alpha_schemes(crossing):
    prep, ref = crossing
    # coupled: re-assembled and re-factored every step, the tyres inside K(t), C(t) — an
    # independent route to the same discrete equations: solver precision
    coupled = march(prep.system, "coupled")
    assert rel_diff(coupled.q, ref.q) < 1e-9
    assert rel_diff(coupled.contact_force, ref.contact_force) < 1e-9
    for tol in (1e-10, 1e-6):  # the iterative method: 10 x its tolerance (as for Newmark)
        res = march(prep.system, "iterative", tolerance=tol)
        assert rel_diff(res.q, ref.q) < 10 * tol
        assert rel_diff(res.contact_force, ref.contact_force) < 10 * tol
    bilateral = march(prep.system, "lagrange", contact="bilateral")
    history = march(prep.system, "iterative-history", tolerance=1e-11, contact="bilateral")
    assert rel_diff(history.q, bilateral.q) < 1e-9
    # the scheme damps: the result differs from average acceleration at this Δt, but little
    plain = make_case(bridge=DAMPED, vehicles=TRUCK, road=ISO_B, solver={"dt": 5e-3})
    avg = march(prepare(plain).system, "lagrange")
    assert 1e-6 < rel_diff(ref.q[:, : prep.system.nb], avg.q[:, : prep.system.nb]) < 0.05


def test_lockstep_equals_solo_with_the_alpha_schemes():
    preps = [
        prepare(
            make_case(
                vehicles=[{"model": "5-axle-articulated", "speed": v, "start": -13.0}],
                road=ISO_B,
                solver={"dt": 2e-3, "newmark": {"scheme": "generalized-alpha", "rho_inf": 0.5}},
            ),
            seed=k,
        )
        for k, v in enumerate([14.0, 27.0])
    ]
    batch = march_lockstep([p.system for p in preps])
    for p, b in zip(preps, batch, strict=True):
        solo = march(p.system, "lagrange")
        assert rel_diff(b.q, solo.q) < 1e-10
        assert rel_diff(b.contact_force, solo.contact_force) < 1e-10


def test_every_method_is_exact_for_prescribed_moving_forces_with_an_alpha_scheme():
    case = make_case(
        vehicles=[
            {"model": moving_force(1e5), "speed": 20.0, "start": 0.0},
            {"model": moving_force(5e4), "speed": 15.0, "start": 25.0, "direction": -1},
        ],
        bridge=dict(SS25, elements_per_span=10),
        solver={"dt": 5e-3, "newmark": {"scheme": "hht-alpha", "alpha": 0.1}},
    )
    prep = prepare(case)
    ref = march(prep.system, "lagrange")
    for name in METHODS:
        assert rel_diff(march(prep.system, name).q, ref.q) < 1e-10, name


def test_a_moving_mass_keeps_its_force_on_the_rigid_road_with_an_alpha_scheme():
    """Rigid contact: the constraint gives the blended multiplier; the force recovered from it
    is the weight on a smooth rigid road, and the Lagrange and iterative methods agree."""
    case = make_case(
        vehicles=[{"model": {"kind": "moving-mass", "mass": 5750.0}, "speed": 20.0, "start": -2}],
        bridge=dict(SS25, elements_per_span=16),
        solver={"dt": 3e-3, "newmark": "generalized-alpha"},
    )
    prep = prepare(case)
    road = march(prep.system, "moving-force")
    assert np.allclose(road.contact_force, 5750.0 * case.gravity, rtol=1e-12)
    ref = march(prep.system, "lagrange")
    res = march(prep.system, "iterative", tolerance=1e-11)
    assert rel_diff(res.q, ref.q) < 1e-9
    assert rel_diff(res.contact_force, ref.contact_force) < 1e-9


def test_the_alpha_schemes_converge_to_average_acceleration_at_second_order():
    """Both schemes are second order, so their difference at a Δt falls as Δt² (the set-up of
    test_crossing_closed_form.py::test_newmark_is_second_order_on_a_coupled_case)."""
    vehicles = [{"model": "quarter-car", "speed": 20.0, "start": -5.0}]
    road = {"profile": "harmonic", "amplitude": 0.002, "wavelength": 6.0}
    bridge = dict(SS25, elements_per_span=8, damping={"ratio": 0.03})

    def run(dt, newmark):
        res = simulate(
            make_case(
                bridge=bridge, vehicles=vehicles, road=road, solver={"dt": dt, "newmark": newmark}
            )
        )
        return res.sensor("midspan").deflection

    dts = np.array([4e-3, 2e-3, 1e-3, 5e-4])
    for newmark in ("generalized-alpha", {"scheme": "hht-alpha", "alpha": 0.1}):
        diffs = [np.abs(run(dt, newmark) - run(dt, "average-acceleration")).max() for dt in dts]
        slope = np.polyfit(np.log(dts), np.log(diffs), 1)[0]
        assert 1.9 < slope < 2.1, (newmark, slope, diffs)


# --- the stability check and the case keys ---------------------------------------------------


def test_the_stability_check_accepts_the_alpha_schemes_at_any_step():
    for name in ("generalized-alpha", "hht-alpha"):
        assert NEWMARK_PRESETS[name].unconditionally_stable
        assert NEWMARK_PRESETS[name].critical_dt(1e6) == math.inf
        # 50 ms is far beyond linear acceleration's limit on this bridge (~1.5e-5 s)
        prep = prepare(make_case(vehicles=TRUCK, solver={"dt": 0.05, "newmark": name}))
        assert prep.dt == 0.05
    with pytest.raises(InputError) as info:
        prepare(make_case(vehicles=TRUCK, solver={"dt": 0.05, "newmark": "linear-acceleration"}))
    assert info.value.problems[0].path == ("solver", "dt")


@pytest.mark.parametrize(
    ("newmark", "expected"),
    [
        ("generalized-alpha", generalized_alpha(0.8)),
        ({"scheme": "generalized-alpha", "rho_inf": 0.6}, generalized_alpha(0.6)),
        ({"scheme": "generalized-alpha"}, generalized_alpha(0.8)),
        ("hht-alpha", hht_alpha(0.05)),
        ({"scheme": "hht-alpha", "alpha": 0.2}, hht_alpha(0.2)),
        ({"scheme": "hht-alpha", "rho_inf": 0.75}, hht_alpha(rho_inf=0.75)),
        ({"gamma": 0.5, "beta": 0.25}, NewmarkParameters(0.5, 0.25)),
    ],
)
def test_the_case_keys_name_the_scheme_and_results_record_it(newmark, expected):
    prep = prepare(make_case(vehicles=TRUCK, solver={"dt": 4e-3, "newmark": newmark}))
    assert prep.newmark == expected
    nm = prep.system.newmark
    assert (nm.gamma, nm.beta, nm.alpha_m, nm.alpha_f) == (
        expected.gamma,
        expected.beta,
        expected.alpha_m,
        expected.alpha_f,
    )


def test_results_record_the_scheme():
    res = simulate(
        make_case(
            vehicles=[{"model": moving_force(1e5), "speed": 25.0, "start": 0.0}],
            solver={"dt": 1e-2, "newmark": {"scheme": "hht-alpha", "alpha": 0.1}},
        )
    )
    recorded = res.info["newmark"]
    assert recorded["scheme"] == "hht-alpha"
    assert recorded["alpha_m"] == 0.0 and recorded["alpha_f"] == 0.1
    assert recorded["rho_inf"] == pytest.approx(0.9 / 1.1)
    assert recorded["gamma"] == pytest.approx(0.6) and recorded["beta"] == pytest.approx(0.3025)


@pytest.mark.parametrize(
    ("newmark", "message"),
    [
        (
            {"scheme": "generalized-alpha", "rho_inf": 1.5},
            "solver.newmark.rho_inf: must be in [0, 1], got 1.5",
        ),
        (
            {"scheme": "generalized-alpha", "rho_inf": -0.1},
            "solver.newmark.rho_inf: must be in [0, 1], got -0.1",
        ),
        (
            {"scheme": "hht-alpha", "alpha": 0.5},
            "solver.newmark.alpha: must be in [0, 0.333333], got 0.5",
        ),
        (
            {"scheme": "hht-alpha", "rho_inf": 0.3},
            "solver.newmark: rho_inf of hht-alpha must be in [0.5, 1], got 0.3",
        ),
        (
            {"scheme": "generalized-alpha", "gamma": 0.5},
            "solver.newmark: scheme generalized-alpha takes rho_inf, not gamma",
        ),
        ({"gamma": 0.5}, "solver.newmark: needs both gamma and beta"),
        ({"scheme": "wilson"}, "solver.newmark.scheme:"),
    ],
)
def test_bad_scheme_values_are_one_line_errors_at_their_key(newmark, message):
    with pytest.raises(InputError) as info:
        prepare(make_case(vehicles=TRUCK, solver={"dt": 4e-3, "newmark": newmark}))
    text = str(info.value)
    assert message in text, text
    assert "\n" not in text.strip(), text
