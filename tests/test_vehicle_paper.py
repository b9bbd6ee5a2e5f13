"""The seed paper's closed forms, where they are right, and its printing errors, one by one.

Cantero, OBrien & González (2010), eqs. (1)–(26), read with ERRATA.md item 8: b_i is the
longitudinal and a_i the lateral (positive left) coordinate of wheel i from its body's centre of
gravity, wb = a_i + a_io the track, h1 = x_tractor, h3 = −x_trailer (eq. 1), h2 = z_tractor,
h4 = z_trailer. k_i, c_i are per wheel (a 3D axle's totals split between its wheels).
"""

from __future__ import annotations

import numpy as np
import pytest

from vbi.config import Document
from vbi.input import vehicle_spec_from
from vbi.vehicle import build_vehicles

# The closed forms and the assembly are two roundings of the same sums: 1e-12 of the largest
# entry is a few hundred ulps, far below any printed-term error (which is O(1) of an entry).
RTOL = 1e-12


def _axle(x, mu, k, c, kt, ct, track=None, s_track=None):
    axle = {"x": x, "unsprung_mass": mu, "suspension": {"k": k, "c": c}, "tyre": {"k": kt, "c": ct}}
    if track is not None:
        axle["track"] = track
        if s_track is not None:
            axle["suspension_track"] = s_track
    return axle


def articulated(dimensions=2, s_track=None):
    """A 2 + 3 articulated vehicle with all values different (so that typos show)."""
    t3 = 2.0 if dimensions == 3 else None
    s3 = s_track if dimensions == 3 else None
    data = {
        "kind": "articulated",
        "dimensions": dimensions,
        "tractor": {
            "mass": 4500.0,
            "pitch_inertia": 4600.0,
            "axles": [
                _axle(1.3, 700.0, 4.0e5, 1.0e4, 1.75e6, 3.0e3, t3, s3),
                _axle(-2.2, 1100.0, 1.0e6, 2.0e4, 3.5e6, 4.0e3, t3, s3),
            ],
        },
        "trailer": {
            "mass": 31450.0,
            "pitch_inertia": 163000.0,
            "articulation": {
                "x_tractor": -1.8,
                "x_trailer": 6.15,
                "z_tractor": 0.2,
                "z_trailer": -0.6,
            },
            "axles": [
                _axle(-1.5, 750.0, 0.8e6, 1.5e4, 3.0e6, 5.0e3, t3, s3),
                _axle(-2.8, 800.0, 0.9e6, 1.6e4, 3.1e6, 6.0e3, t3, s3),
                _axle(-4.1, 850.0, 1.1e6, 1.7e4, 3.2e6, 7.0e3, t3, s3),
            ],
        },
    }
    if dimensions == 3:
        data["tractor"]["roll_inertia"] = 2500.0
        data["trailer"]["roll_inertia"] = 30000.0
    return data


def build(data):
    (vehicle,) = build_vehicles(vehicle_spec_from(Document(data, "<paper>")))
    return vehicle


class Paper:
    """The paper's symbols for a vehicle file (d = 0 unless the file says otherwise)."""

    def __init__(self, data):
        self.three_d = data["dimensions"] == 3
        tr, tl = data["tractor"], data["trailer"]
        hinge = tl["articulation"]
        self.mT, self.mS = tr["mass"], tl["mass"]
        self.ITy, self.ISy = tr["pitch_inertia"], tl["pitch_inertia"]
        self.ITx, self.ISx = tr.get("roll_inertia", 0.0), tl.get("roll_inertia", 0.0)
        self.h1, self.h3 = hinge["x_tractor"], -hinge["x_trailer"]
        self.h2, self.h4 = hinge["z_tractor"], hinge["z_trailer"]
        self.wheels = []  # (body "T"/"S", b, a, m, k, c, kt, ct, d, wb)
        for body, spec in (("T", tr), ("S", tl)):
            for axle in spec["axles"]:
                sides = [(1.0, 0.5), (-1.0, 0.5)] if self.three_d else [(0.0, 1.0)]
                for sign, share in sides:
                    wb = axle.get("track", 1.0)
                    d = (wb - axle.get("suspension_track", wb)) / 2 if self.three_d else 0.0
                    own = axle.get({1.0: "left", -1.0: "right"}.get(sign), {})
                    spring = own.get(
                        "suspension", {k: share * v for k, v in axle["suspension"].items()}
                    )
                    self.wheels.append(
                        (
                            body,
                            axle["x"],
                            sign * wb / 2,
                            share * axle["unsprung_mass"],
                            spring["k"],
                            spring["c"],
                            share * axle["tyre"]["k"],
                            share * axle["tyre"]["c"],
                            d,
                            wb,
                        )
                    )
        mt = self.mT + sum(w[3] for w in self.wheels if w[0] == "T")
        ms = self.mS + sum(w[3] for w in self.wheels if w[0] == "S")
        self.m = mt * ms / (mt + ms)  # eq. (14)

    def _body_dofs(self):
        return [0, 1, 2, 3, 4] if self.three_d else [0, 1, 3]

    def M(self):
        """Eqs. (11)-(13)."""
        p = self
        M1 = np.zeros((5, 5))
        M1[0, :] = [p.mT + p.mS, p.mS * p.h1, 0, p.mS * p.h3, 0]
        M1[1, 1:] = [
            p.ITy + p.mS * p.h1**2 + p.m * p.h2**2,
            0,
            p.mS * p.h1 * p.h3 - p.m * p.h2 * p.h4,
            0,
        ]
        M1[2, 2:] = [p.ITx, 0, 0]
        M1[3, 3:] = [p.ISy + p.mS * p.h3**2 + p.m * p.h4**2, 0]
        M1[4, 4] = p.ISx
        M1 = np.triu(M1) + np.triu(M1, 1).T
        keep = self._body_dofs()
        return _blocks(
            M1[np.ix_(keep, keep)],
            np.zeros((len(keep), len(p.wheels))),
            np.diag([w[3] for w in p.wheels]),
        )

    def K1(self, col=4):
        """Eq. (16) with ERRATA item 3 applied and (1,1) = Σ_T k_i + Σ_S k_i."""
        p, K1 = self, np.zeros((5, 5))
        for body, b, a, _m, k, c, *_ in p.wheels:
            s = (k, c)[col == 5]
            g = np.array([1, b, a, 0, 0]) if body == "T" else np.array([1, p.h1, 0, p.h3 + b, a])
            K1 += s * np.outer(g, g)
        return K1

    def K2(self, col=4):
        """Eq. (17) with ERRATA item 4 applied (columns: wheels)."""
        p, K2 = self, np.zeros((5, len(self.wheels)))
        for j, (body, b, a, _m, k, c, *_) in enumerate(p.wheels):
            s = (k, c)[col == 5]
            K2[:, j] = s * (
                np.array([1, b, a, 0, 0]) if body == "T" else np.array([1, p.h1, 0, p.h3 + b, a])
            )
        return K2

    def K3(self, col=4):
        """Eqs. (18)-(19) with ERRATA item 6 applied."""
        p, n = self, len(self.wheels)
        K3 = np.zeros((n, n))
        for i, wheel in enumerate(p.wheels):
            k, kt = (wheel[4], wheel[6]) if col == 4 else (wheel[5], wheel[7])
            d, wb = wheel[8], wheel[9]
            K3[i, i] += (1 - d / wb) ** 2 * k + kt
            if p.three_d:
                io = i + 1 if i % 2 == 0 else i - 1
                K3[io, io] += (d / wb) ** 2 * k
                K3[i, io] += (1 - d / wb) * (d / wb) * k
                K3[io, i] += (1 - d / wb) * (d / wb) * k
        return K3

    def K(self, col=4):
        keep = self._body_dofs()
        K1, K2 = self.K1(col), self.K2(col)
        return _blocks(K1[np.ix_(keep, keep)], -K2[keep], self.K3(col))


def _blocks(A, B, D):
    return np.block([[A, B], [B.T, D]])


def _close(a, b):
    np.testing.assert_allclose(a, b, rtol=0, atol=RTOL * np.abs(b).max())


# --------------------------------------------------------------------------- closed forms


@pytest.mark.parametrize("dimensions", [2, 3])
def test_closed_forms_equal_assembly_without_offsets(dimensions):
    """Where the paper is right (d = 0; errata 1, 3, 4, 6 applied), M, K, C are equal."""
    data = articulated(dimensions)
    vehicle, paper = build(data), Paper(data)
    _close(vehicle.M, paper.M())
    _close(vehicle.K, paper.K(4))
    _close(vehicle.C, paper.K(5))


def test_dof_order_is_the_papers():
    assert build(articulated(3)).dof_names[:5] == ("y_T", "theta_T", "beta_T", "theta_S", "beta_S")
    assert build(articulated(2)).dof_names[:3] == ("y_T", "theta_T", "theta_S")


# --------------------------------------------------------------------------- printing errors


def test_erratum_1_eq2_trailer_pitch_inertia_coupling_is_mS_h3():
    """Eq. (2) prints m_T h3 θ̈_S; the trailer's vertical KE ½ m_S (ẏ_T + h1 θ̇_T + h3 θ̇_S)²
    gives m_S h3, as M1(1,4) and eq. (5) print."""
    vehicle, p = build(articulated()), Paper(articulated())
    entry = vehicle.M[0, vehicle.dof_names.index("theta_S")]
    assert entry == pytest.approx(p.mS * p.h3, rel=1e-14)
    assert entry != pytest.approx(p.mT * p.h3, rel=1e-3)


def test_erratum_2_eq8_trailer_wheels_couple_to_trailer_roll():
    """Eq. (8) writes the trailer's roll terms with β_T: the trailer's springs hang from the
    trailer, so its wheels couple to β_S and not to β_T."""
    vehicle = build(articulated(3))
    names = vehicle.dof_names
    for j in range(4, 10):  # the six trailer wheels (axles 3-5, left and right)
        w = vehicle.wheel_dof[j]
        assert vehicle.K[w, names.index("beta_T")] == 0.0
        assert vehicle.K[w, names.index("beta_S")] != 0.0


def test_erratum_3_K1_entries():
    """K1(4,4) printed Σ_T a_i² k_i is Σ_S (h3 + b_i)² k_i; K1(2,4) printed h_i Σ_S(...) is
    h1 Σ_S (h3 + b_i) k_i; K1(2,5) k_j is k_i. Also (not in ERRATA.md): K1(1,1) printed Σ_T k_i
    must be Σ_T k_i + Σ_S k_i, as eq. (2) itself has both sums."""
    data = articulated(3)
    vehicle, p = build(data), Paper(data)
    K = vehicle.K
    tr = [w for w in p.wheels if w[0] == "T"]
    tl = [w for w in p.wheels if w[0] == "S"]
    printed_44 = sum(w[2] ** 2 * w[4] for w in tr)
    right_44 = sum((p.h3 + w[1]) ** 2 * w[4] for w in tl)
    assert K[3, 3] == pytest.approx(right_44, rel=1e-13) and K[3, 3] != pytest.approx(printed_44)
    assert K[1, 3] == pytest.approx(p.h1 * sum((p.h3 + w[1]) * w[4] for w in tl), rel=1e-13)
    assert K[1, 4] == pytest.approx(p.h1 * sum(w[2] * w[4] for w in tl), abs=1e-6 * K[1, 1])
    printed_11 = sum(w[4] for w in tr)
    assert K[0, 0] == pytest.approx(printed_11 + sum(w[4] for w in tl), rel=1e-14)
    assert K[0, 0] > 2 * printed_11
    # C1 (eq. 22) is K1 with c for k
    _close(vehicle.C[:5, :5], p.K1(5))


def test_erratum_4_K2_trailer_columns():
    """K2 row 2, trailer columns: printed h_{T+j} k_{T+j} is h1 k_{T+j} (the trailer's springs
    act on the tractor's pitch through the hinge, arm h1); row 5: a_{T+j} k_{T+1} is
    a_{T+j} k_{T+j} (the trailer's k differ here, so k_{T+1} would be wrong)."""
    data = articulated(3)
    vehicle, p = build(data), Paper(data)
    for j, w in enumerate(p.wheels):
        if w[0] != "S":
            continue
        col = vehicle.wheel_dof[j]
        assert -vehicle.K[1, col] == pytest.approx(p.h1 * w[4], rel=1e-14)
        assert -vehicle.K[4, col] == pytest.approx(w[2] * w[4], rel=1e-14)
    first_trailer_k = p.wheels[4][4]
    assert -vehicle.K[4, vehicle.wheel_dof[9]] != pytest.approx(p.wheels[9][2] * first_trailer_k)


def test_erratum_5_and_own_finding_suspension_offsets():
    """With an offset d (springs at ±suspension_track/2, wheels at ±wb/2): the body–wheel
    coupling of wheel i is (1 − d_i/wb) k_i + (d_io/wb) k_io (ERRATA 5, eq. 7), not k_i as in
    eq. (17); and (own finding) the springs' roll arm is their own lateral position a_i − d_i,
    not the wheel's a_i used in eqs. (2)-(8) and K1, K2: K1(3,3) is Σ (a_i − d_i)² k_i."""
    data = articulated(3, s_track=1.2)
    for axle in data["tractor"]["axles"] + data["trailer"]["axles"]:
        axle["left"] = {"suspension": {"k": 0.3 * axle["suspension"]["k"], "c": 1e3}}
    vehicle, p = build(data), Paper(data)
    y_t = 0
    for j, w in enumerate(p.wheels):
        io = j + 1 if j % 2 == 0 else j - 1
        d, wb, k_io, d_io = w[8], w[9], p.wheels[io][4], p.wheels[io][8]
        expected = (1 - d / wb) * w[4] + (d_io / wb) * k_io
        assert -vehicle.K[y_t, vehicle.wheel_dof[j]] == pytest.approx(expected, rel=1e-14)
        assert -vehicle.K[y_t, vehicle.wheel_dof[j]] != pytest.approx(w[4], rel=1e-3)
    tr = [w for w in p.wheels if w[0] == "T"]
    lever = [abs(w[2]) - w[8] for w in tr]
    roll = vehicle.K[2, 2]
    assert roll == pytest.approx(sum(a**2 * w[4] for a, w in zip(lever, tr, strict=True)), 1e-14)
    assert roll != pytest.approx(sum(w[2] ** 2 * w[4] for w in tr), rel=1e-2)


def test_erratum_6_K3_cross_term_is_symmetric():
    """K3(i, io): printed (1 − d_i/wb)(d_i/wb) k_i + (1 − d_io/wb)(d_i/wb) k_io is not symmetric
    when d_i ≠ d_io; the axle-bar kinematics (e_i = (1 − d_i/wb) y_i + (d_i/wb) y_io − ...)
    give (1 − d_i/wb)(d_i/wb) k_i + (1 − d_io/wb)(d_io/wb) k_io, symmetric. vbi's axles have
    equal offsets, for which both agree with the assembled entry."""
    wb, d_i, d_io, k_i, k_io = 2.0, 0.3, 0.7, 4e5, 6e5

    def printed(d_a, d_b, k_a, k_b):
        return (1 - d_a / wb) * (d_a / wb) * k_a + (1 - d_b / wb) * (d_a / wb) * k_b

    def energy(d_a, d_b, k_a, k_b):  # ½ k (g·z)² of both springs, cross term of the Hessian
        g_a = np.array([1 - d_a / wb, d_a / wb])  # spring a (near wheel a) on (y_a, y_b)
        g_b = np.array([d_b / wb, 1 - d_b / wb])
        return (k_a * np.outer(g_a, g_a) + k_b * np.outer(g_b, g_b))[0, 1]

    assert printed(d_i, d_io, k_i, k_io) != pytest.approx(printed(d_io, d_i, k_io, k_i))
    assert energy(d_i, d_io, k_i, k_io) == pytest.approx(energy(d_io, d_i, k_io, k_i), 1e-15)
    corrected = (1 - d_i / wb) * (d_i / wb) * k_i + (1 - d_io / wb) * (d_io / wb) * k_io
    assert energy(d_i, d_io, k_i, k_io) == pytest.approx(corrected, rel=1e-15)
    data = articulated(3, s_track=1.2)
    vehicle, p = build(data), Paper(data)
    w = p.wheels[0]
    d = w[8]
    both = (1 - d / w[9]) * (d / w[9]) * (w[4] + p.wheels[1][4])
    assert vehicle.K[vehicle.wheel_dof[0], vehicle.wheel_dof[1]] == pytest.approx(both, 1e-14)


def test_erratum_7_force_vector_has_five_zeros():
    """Eq. (26) starts with four zeros; the road enters only the wheel rows, after the five
    body DOFs: f = Σ_j (kt_j r_j + ct_j ṙ_j) e_{wheel_dof[j]}."""
    vehicle = build(articulated(3))
    assert vehicle.n_dofs - vehicle.n_wheels == 5
    assert vehicle.wheel_dof.min() == 5
    # the tyre is in K as a spring to ground: K z with all DOFs = r minus the suspension part
    r = np.linspace(0.001, 0.01, vehicle.n_wheels)
    z = np.zeros(vehicle.n_dofs)
    z[vehicle.wheel_dof] = r
    z[0] = 0.0
    tyres_only = np.zeros(vehicle.n_dofs)
    tyres_only[vehicle.wheel_dof] = vehicle.tyre_k * r
    suspensions = vehicle.K - np.diag(
        np.bincount(vehicle.wheel_dof, vehicle.tyre_k, minlength=vehicle.n_dofs)
    )
    np.testing.assert_allclose(vehicle.K @ z - suspensions @ z, tyres_only, rtol=1e-12)


def test_erratum_8_coordinates_and_signs():
    """b is longitudinal (pitch arm), a lateral (roll arm), wb = a_i + a_io the track; eq. (1)
    y_S = y_T + h1 θ_T + h3 θ_S holds with h1 = x_tractor (the hinge from the tractor's CG) and
    h3 = −x_trailer (the trailer's CG from the hinge), both along +b."""
    data = articulated(3)
    vehicle, p = build(data), Paper(data)
    names = vehicle.dof_names
    # gravity acts on the trailer's CG, so its weight vector is m_S (e_yT + h1 e_θT + h3 e_θS)
    # plus the tractor's and the wheels' own contributions
    w = vehicle.weights
    assert w[names.index("theta_S")] == pytest.approx(p.mS * p.h3, rel=1e-14)
    assert w[names.index("theta_T")] == pytest.approx(p.mS * p.h1, rel=1e-14)
    tr_wheels = [wh for wh in p.wheels if wh[0] == "T"]
    assert vehicle.K[1, 1] == pytest.approx(
        sum(wh[1] ** 2 * wh[4] for wh in tr_wheels)
        + p.h1**2 * sum(wh[4] for wh in p.wheels if wh[0] == "S"),
        rel=1e-14,
    )
    np.testing.assert_allclose(vehicle.wheel_lateral[:2], [1.0, -1.0])  # wb = a_i + a_io = 2


def test_erratum_9_equations_are_about_static_equilibrium():
    """No gravity in eqs. (2)-(26): on a flat road f = 0 and the paper's z0 = K⁻¹ f(0) is 0.
    The weight enters separately: K z0 = f_gravity, and the static tyre loads (added to the
    dynamic contact forces) sum to the weight."""
    vehicle = build(articulated(3))
    f_road = np.zeros(vehicle.n_dofs)
    assert np.allclose(np.linalg.solve(vehicle.K, f_road), 0.0)
    z0 = vehicle.static_state(9.81)
    np.testing.assert_allclose(vehicle.K @ z0, vehicle.gravity_load(9.81), atol=1e-8)
    assert vehicle.static_wheel_loads(9.81).sum() == pytest.approx(vehicle.gross_weight(9.81))
