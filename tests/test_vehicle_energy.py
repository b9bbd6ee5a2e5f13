"""Independent derivation of the vehicle's M, K, C and gravity load from energies.

The multibody system is written here from scratch, not through vbi's kinematic vectors: the
finite (nonlinear) positions of every mass centre and spring end in terms of the full
coordinates — each body's forward translation u, bounce w, pitch θ (nose up) and roll β (left
up), one vertical coordinate per wheel — with the hinge constraint solved exactly for the
trailer's centre of gravity (its longitudinal and vertical components; lateral motion is outside
the model, as in the paper), and the axle a rigid bar turning between its two wheels.

- Velocities are complex-step directional derivatives of the positions (exact to round-off).
- T(q̇) is exactly quadratic, so M follows from polarisation of T; the common forward
  translation u_T carries no force, so its momentum is zero and it is eliminated by the Schur
  complement (Routh reduction) — the step that produces the paper's auxiliary mass.
- K is the Hessian of the spring energy at the static point, from Re V(i h d) = −½ h² dᵀ K d +
  O(h⁴) (no subtraction, so round-off stays at machine precision), then polarisation.
"""

from __future__ import annotations

import numpy as np
import pytest

from vbi.config import Document
from vbi.input import vehicle_spec_from
from vbi.vehicle import build_vehicles

# Agreement "to round-off": entries are compared relative to the largest entry of the matrix;
# complex-step and polarisation lose at most a few ulps per operation.
RTOL = 1e-11


# --------------------------------------------------------------------------- random vehicles


def _spring(rng, k_lo, k_hi):
    return {"k": float(rng.uniform(k_lo, k_hi)), "c": float(rng.uniform(1e3, 3e4))}


def _axle(rng, x, three_d, asymmetric):
    axle = {
        "x": float(x),
        "unsprung_mass": float(rng.uniform(300, 1500)),
        "suspension": _spring(rng, 2e5, 2e6),
        "tyre": _spring(rng, 1e6, 4e6),
    }
    if three_d:
        axle["track"] = float(rng.uniform(1.7, 2.1))
        axle["suspension_track"] = float(rng.uniform(0.8, 2.3))  # offsets d of both signs
        if asymmetric:
            axle["left"] = {
                "unsprung_mass": float(rng.uniform(200, 700)),
                "tyre": _spring(rng, 5e5, 2e6),
            }
            axle["right"] = {"suspension": _spring(rng, 1e5, 1e6)}
    return axle


def _axles(rng, n, start, three_d, asymmetric):
    xs = start - np.cumsum(rng.uniform(1.0, 3.0, n))
    return [_axle(rng, x, three_d, asymmetric) for x in xs]


def random_vehicle(seed: int, three_d: bool, trailer: bool, asymmetric: bool = False) -> dict:
    """A random vehicle file (as data), geometrically valid."""
    rng = np.random.default_rng(seed)
    tractor = {
        "mass": float(rng.uniform(3e3, 2e4)),
        "pitch_inertia": float(rng.uniform(3e3, 1e5)),
        "axles": _axles(rng, int(rng.integers(1 if trailer else 2, 4)), 3.0, three_d, asymmetric),
    }
    data = {
        "kind": "articulated" if trailer else "rigid",
        "dimensions": 3 if three_d else 2,
        "tractor": tractor,
    }
    if three_d:
        tractor["roll_inertia"] = float(rng.uniform(1e3, 2e4))
    if trailer:
        n_trailer = int(
            rng.integers(3 - len(tractor["axles"]) if len(tractor["axles"]) < 2 else 1, 4)
        )
        x_tractor = tractor["axles"][-1]["x"] + rng.uniform(0.2, 1.0)
        x_trailer = float(rng.uniform(4.0, 8.0))
        data["trailer"] = {
            "mass": float(rng.uniform(5e3, 4e4)),
            "pitch_inertia": float(rng.uniform(2e4, 5e5)),
            "articulation": {
                "x_tractor": float(x_tractor),
                "x_trailer": x_trailer,
                "z_tractor": float(rng.uniform(-0.5, 1.0)),
                "z_trailer": float(rng.uniform(-1.5, 0.5)),
            },
            "axles": _axles(rng, n_trailer, -1.5, three_d, asymmetric),
        }
        if three_d:
            data["trailer"]["roll_inertia"] = float(rng.uniform(5e3, 6e4))
    return data


# --------------------------------------------------------------------------- the multibody system


def rotate(theta, beta, p):
    """Body point p = (x fwd, y left, z up) after roll β (left side up) then pitch θ (nose up)."""
    x, y, z = p
    y, z = y * np.cos(beta) - z * np.sin(beta), y * np.sin(beta) + z * np.cos(beta)
    x, z = x * np.cos(theta) - z * np.sin(theta), x * np.sin(theta) + z * np.cos(theta)
    return np.array([x, y, z])


class Multibody:
    """Positions of the bodies, wheels and spring ends as functions of the coordinates."""

    def __init__(self, data: dict):
        self.data = data
        self.three_d = data["dimensions"] == 3
        self.bodies = ["tractor"] + (["trailer"] if "trailer" in data else [])
        tractor = data["tractor"]
        pitch_t = "trailer" in data or len(tractor["axles"]) >= 2
        names = ["u_T", "y_T"] + ["theta_T"] * pitch_t + ["beta_T"] * self.three_d
        if "trailer" in data:
            names += ["theta_S"] + ["beta_S"] * self.three_d
        self.wheels = []  # (body, axle dict, side, name)
        count = 0
        for body in self.bodies:
            for axle in data[body]["axles"]:
                count += 1
                sides = ["left", "right"] if self.three_d else [None]
                for side in sides:
                    name = f"y_{count}" + {"left": "L", "right": "R", None: ""}[side]
                    self.wheels.append((body, axle, side, name))
                    names.append(name)
        self.names = names

    def value(self, q, name):
        return q[self.names.index(name)] if name in self.names else 0.0

    def frame(self, q, body):
        """(CG position (x, z), pitch, roll) of a body."""
        theta = self.value(q, "theta_T" if body == "tractor" else "theta_S")
        beta = self.value(q, "beta_T" if body == "tractor" else "beta_S")
        if body == "tractor":
            return np.array([self.value(q, "u_T"), self.value(q, "y_T")]), theta, beta
        hinge = self.data["trailer"]["articulation"]
        cg_t, th_t, be_t = self.frame(q, "tractor")
        p_t = rotate(th_t, be_t, (hinge["x_tractor"], 0.0, hinge["z_tractor"]))
        p_s = rotate(theta, beta, (hinge["x_trailer"], 0.0, hinge["z_trailer"]))
        # the hinge is one point: trailer CG = hinge - (hinge relative to the trailer CG);
        # its rest position is subtracted so that the coordinates are displacements
        rest = np.array([hinge["x_tractor"], hinge["z_tractor"]]) - np.array(
            [hinge["x_trailer"], hinge["z_trailer"]]
        )
        return cg_t + p_t[[0, 2]] - p_s[[0, 2]] - rest, theta, beta

    def body_point(self, q, body, x, y):
        """Vertical displacement of the body point at (x, y) (at CG height)."""
        cg, theta, beta = self.frame(q, body)
        return cg[1] + rotate(theta, beta, (x, y, 0.0))[2]

    def per_wheel(self, axle, side, key):
        if side is not None and side in axle and key in axle[side]:
            return axle[side][key]
        total = axle[key]
        if side is None:
            return total
        if key == "unsprung_mass":
            return total / 2
        return {"k": total["k"] / 2, "c": total.get("c", 0.0) / 2}

    def springs(self, q):
        """(stiffness, damping, extension) of every suspension and tyre."""
        out = []
        for body, axle, side, name in self.wheels:
            y_w = self.value(q, name)
            if side is None:
                axle_z, lateral = y_w, 0.0
            else:
                number = name[2:-1]
                y_l, y_r = self.value(q, f"y_{number}L"), self.value(q, f"y_{number}R")
                t = axle["track"]
                lateral = axle.get("suspension_track", t) / 2 * (1 if side == "left" else -1)
                phi = np.arctan((y_l - y_r) / t)  # the axle as a rigid bar between its wheels
                axle_z = (y_l + y_r) / 2 + lateral / np.cos(phi) * np.sin(phi)
            spring = self.per_wheel(axle, side, "suspension")
            tyre = self.per_wheel(axle, side, "tyre")
            body_z = self.body_point(q, body, axle["x"], lateral)
            out.append((spring["k"], spring.get("c", 0.0), axle_z - body_z))
            out.append((tyre["k"], tyre.get("c", 0.0), y_w))
        return out

    def masses(self, q):
        """(mass, position (x, z)) of every translating mass; wheels move forward with
        their body's translation."""
        out = []
        for body in self.bodies:
            cg, _, _ = self.frame(q, body)
            out.append((self.data[body]["mass"], cg))
        for body, axle, side, name in self.wheels:
            cg, _, _ = self.frame(q, body)
            mass = self.per_wheel(axle, side, "unsprung_mass")
            out.append((mass, np.array([cg[0], self.value(q, name)])))
        return out

    def rotations(self, q):
        out = []
        for body, suffix in zip(self.bodies, "TS", strict=False):
            out.append((self.data[body]["pitch_inertia"], self.value(q, f"theta_{suffix}")))
            if self.three_d:
                out.append((self.data[body]["roll_inertia"], self.value(q, f"beta_{suffix}")))
        return out

    # energies ----------------------------------------------------------------

    def kinetic(self, qdot):
        h = 1e-30  # complex step: velocity = Im r(i h q̇) / h exactly
        q = 1j * h * np.asarray(qdot, dtype=complex)
        T = 0.0
        for mass, pos in self.masses(q):
            v = np.imag(pos) / h
            T += 0.5 * mass * float(v @ v)
        for inertia, angle in self.rotations(q):
            T += 0.5 * inertia * (np.imag(angle) / h) ** 2
        return T

    def quadratic_at_rest(self, energy, d):
        """dᵀ H d for H the Hessian at q = 0 of ``energy``, via Re E(i h d) = −½ h² dᵀHd."""
        h = 1e-7
        return -2.0 * np.real(energy(1j * h * np.asarray(d, dtype=complex))) / h**2

    def spring_energy(self, q, which=0):
        return sum(0.5 * s[which] * s[2] ** 2 for s in self.springs(q))

    def gravity_force(self, g):
        """Generalised gravity force −∂V_g/∂q at rest, V_g = g Σ m z (complex step)."""
        n, h = len(self.names), 1e-30
        out = np.zeros(n)
        for i in range(n):
            q = np.zeros(n, dtype=complex)
            q[i] = 1j * h
            out[i] = -g * sum(m * np.imag(pos[1]) / h for m, pos in self.masses(q))
        return out


def polarise(quadratic, n):
    """The symmetric matrix A with dᵀ A d = quadratic(d)."""
    eye = np.eye(n)
    A = np.empty((n, n))
    for i in range(n):
        for j in range(n):
            A[i, j] = (quadratic(eye[i] + eye[j]) - quadratic(eye[i] - eye[j])) / 4
    return A


def reduce_common_translation(M, names):
    """Eliminate u_T (zero momentum: no longitudinal force): Schur complement."""
    u = names.index("u_T")
    keep = [i for i in range(len(names)) if i != u]
    return M[np.ix_(keep, keep)] - np.outer(M[keep, u], M[u, keep]) / M[u, u]


def energy_matrices(data):
    """(names, M, K, C, gravity force at g = 9.81) from the independent derivation."""
    mb = Multibody(data)
    n = len(mb.names)
    M_full = polarise(lambda d: 2 * mb.kinetic(d), n)
    K_full = polarise(lambda d: mb.quadratic_at_rest(mb.spring_energy, d), n)
    C_full = polarise(lambda d: mb.quadratic_at_rest(lambda q: mb.spring_energy(q, 1), d), n)
    keep = [i for i, name in enumerate(mb.names) if name != "u_T"]
    names = [mb.names[i] for i in keep]
    assert np.allclose(K_full[:, mb.names.index("u_T")], 0.0)  # no spring resists u_T
    return (
        names,
        reduce_common_translation(M_full, mb.names),
        K_full[np.ix_(keep, keep)],
        C_full[np.ix_(keep, keep)],
        mb.gravity_force(9.81)[keep],
    )


def _close(a, b):
    scale = np.abs(b).max()
    np.testing.assert_allclose(a, b, rtol=0, atol=RTOL * scale)


CASES = [
    (seed, three_d, trailer, asym)
    for seed in range(4)
    for three_d in (False, True)
    for trailer in (False, True)
    for asym in ((False, True) if three_d else (False,))
]


@pytest.mark.parametrize(("seed", "three_d", "trailer", "asymmetric"), CASES)
def test_assembled_matrices_equal_energy_hessians(seed, three_d, trailer, asymmetric):
    data = random_vehicle(seed, three_d, trailer, asymmetric)
    (vehicle,) = build_vehicles(vehicle_spec_from(Document(data, "<random>")))
    names, M, K, C, f_g = energy_matrices(data)
    assert list(vehicle.dof_names) == names
    _close(vehicle.M, M)
    _close(vehicle.K, K)
    _close(vehicle.C, C)
    _close(vehicle.gravity_load(9.81), f_g)


def test_horizontal_inertia_is_present_and_signed():
    """The hinge's horizontal inertia: dropping it breaks agreement; its θ_T θ_S term is
    −m z_tractor z_trailer, i.e. the paper's −m h2 h4 with h2, h4 the hinge heights above the
    tractor's and the trailer's centres of gravity."""
    data = random_vehicle(11, False, True)
    hinge = data["trailer"]["articulation"]
    hinge.update(z_tractor=0.4, z_trailer=-0.9)
    (vehicle,) = build_vehicles(vehicle_spec_from(Document(data, "<random>")))
    _, M, _, _, _ = energy_matrices(data)
    m_t = data["tractor"]["mass"] + sum(a["unsprung_mass"] for a in data["tractor"]["axles"])
    m_s = data["trailer"]["mass"] + sum(a["unsprung_mass"] for a in data["trailer"]["axles"])
    m = m_t * m_s / (m_t + m_s)  # eq. (14)
    i, j = vehicle.dof_names.index("theta_T"), vehicle.dof_names.index("theta_S")
    h1, h3 = hinge["x_tractor"], -hinge["x_trailer"]
    m_trailer = data["trailer"]["mass"]
    expected = m_trailer * h1 * h3 - m * 0.4 * (-0.9)
    assert M[i, j] == pytest.approx(expected, rel=1e-12)
    assert vehicle.M[i, j] == pytest.approx(expected, rel=1e-12)
    assert abs(m * 0.4 * 0.9) > 1e-3 * abs(expected)  # the term matters in this case
