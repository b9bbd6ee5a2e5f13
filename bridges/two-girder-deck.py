"""Make ``two-girder-deck-modes.vtu`` and ``two-girder-deck.yaml``: the modes of a 20 m
two-girder composite deck, computed here by a grillage independent of vbi's beam model.

The deck (SI units): a simply supported span L = 20 m, two steel-concrete girders at
y = ±1.75 m (EI = 6.0e9 N m² each, GJ = 2.0e8 N m², 3600 kg/m each with the slab above
them), a 0.25 m concrete slab between them (E = 35 GPa, ν = 0.2, 2400 kg/m³), diaphragms at
the supports (no twist there). The grillage: longitudinal members on five lines
y = −1.75, −0.875, 0, 0.875, 1.75 m (the girders on the edge lines, slab strips inside) and
transverse slab strips at every node, 40 bays along x. Node DOFs are (w, ∂w/∂y, ∂w/∂x); each
member is a Hermite beam (bending: w and the slope along it, consistent mass) with linear
torsion on the slope across it (GJ/L). Supports: w = 0 and no twist (∂w/∂y = 0) at x = 0 and
x = L. The lowest 12 modes (``scipy.linalg.eigh``), mass-normalised, are written on the
grillage's nodes as a quad mesh of the deck (docs/modal.md). Check: the first (bending) mode
is the beam's π/(2L²) √(EI/m) of the whole section to 0.2 % (printed).

    python bridges/two-girder-deck.py      # rewrites the two files beside this script
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import scipy.linalg as la

from vbi.bridge.modefile import write_mode_file

HERE = Path(__file__).resolve().parent
L, NX, Y = 20.0, 40, np.array([-1.75, -0.875, 0.0, 0.875, 1.75])
E_SLAB, NU, T_SLAB, RHO = 35e9, 0.2, 0.25, 2400.0
G_SLAB = E_SLAB / (2 * (1 + NU))
GIRDER = {"EI": 6.0e9, "GJ": 2.0e8, "m": 3600.0}
N_MODES = 12


def hermite(EI: float, GJ: float, m: float, h: float) -> tuple[np.ndarray, np.ndarray]:
    """K, M (6 × 6) of a member on (w1, s1, t1, w2, s2, t2): s the slope along it, t the slope
    across it (twist)."""
    kb = (
        EI
        / h**3
        * np.array(
            [
                [12, 6 * h, -12, 6 * h],
                [6 * h, 4 * h * h, -6 * h, 2 * h * h],
                [-12, -6 * h, 12, -6 * h],
                [6 * h, 2 * h * h, -6 * h, 4 * h * h],
            ]
        )
    )
    mb = (
        m
        * h
        / 420
        * np.array(
            [
                [156, 22 * h, 54, -13 * h],
                [22 * h, 4 * h * h, 13 * h, -3 * h * h],
                [54, 13 * h, 156, -22 * h],
                [-13 * h, -3 * h * h, -22 * h, 4 * h * h],
            ]
        )
    )
    K, M = np.zeros((6, 6)), np.zeros((6, 6))
    b = [0, 1, 3, 4]
    K[np.ix_(b, b)], M[np.ix_(b, b)] = kb, mb
    K[np.ix_([2, 5], [2, 5])] = GJ / h * np.array([[1, -1], [-1, 1]])
    return K, M


def grillage():
    x = np.linspace(0, L, NX + 1)
    ny = Y.size
    node = np.arange((NX + 1) * ny).reshape(NX + 1, ny)
    n = node.size * 3
    K, M = np.zeros((n, n)), np.zeros((n, n))
    dx, dy = L / NX, np.diff(Y)
    width = np.zeros(ny)  # tributary slab width of each longitudinal line
    width[:-1] += dy / 2
    width[1:] += dy / 2

    def add(a, b, k, mm, along_x: bool):
        # local (w, slope along, slope across) -> global (w, ∂w/∂y, ∂w/∂x)
        perm = [0, 2, 1] if along_x else [0, 1, 2]
        dofs = np.concatenate([3 * a + np.array(perm), 3 * b + np.array(perm)])
        K[np.ix_(dofs, dofs)] += k
        M[np.ix_(dofs, dofs)] += mm

    slab_I = T_SLAB**3 / 12
    for j in range(ny):
        girder = j in (0, ny - 1)
        if girder:
            EI, GJ, m = GIRDER["EI"], GIRDER["GJ"], GIRDER["m"]
        else:
            EI = E_SLAB * width[j] * slab_I
            GJ = G_SLAB * width[j] * T_SLAB**3 / 6
            m = RHO * T_SLAB * width[j]
        k, mm = hermite(EI, GJ, m, dx)
        for i in range(NX):
            add(node[i, j], node[i + 1, j], k, mm, True)
    for i in range(NX + 1):
        strip = dx if 0 < i < NX else dx / 2
        for j in range(ny - 1):
            k, mm = hermite(
                E_SLAB * strip * slab_I, G_SLAB * strip * T_SLAB**3 / 6, 0.0, dy[j]
            )  # slab mass counted once, on the longitudinal lines
            add(node[i, j], node[i, j + 1], k, mm, False)
    fixed = np.concatenate([3 * node[[0, NX]].ravel(), 3 * node[[0, NX]].ravel() + 1])
    free = np.setdiff1d(np.arange(n), fixed)
    Kf, Mf = K[np.ix_(free, free)], M[np.ix_(free, free)]
    # the slab strips carry no mass of their own: give the cross slopes a small rotary inertia
    values, vectors = la.eigh(
        Kf,
        Mf + 1e-9 * np.diag(np.diag(Mf).max() * np.ones(free.size)),
        subset_by_index=[0, N_MODES - 1],
    )
    shapes = np.zeros((n, N_MODES))
    shapes[free] = vectors / np.sqrt(np.einsum("ij,ij->j", vectors, Mf @ vectors))
    w = shapes[0::3]
    w *= np.sign(w[np.abs(w).argmax(axis=0), np.arange(N_MODES)])
    X, YY = np.meshgrid(x, Y, indexing="ij")
    points = np.column_stack([X.ravel(), YY.ravel(), np.zeros(X.size)])
    quads = np.column_stack(
        [node[:-1, :-1].ravel(), node[1:, :-1].ravel(), node[1:, 1:].ravel(), node[:-1, 1:].ravel()]
    )
    return points, quads, w, np.sqrt(values) / (2 * np.pi)


def main() -> None:
    points, quads, w, f = grillage()
    write_mode_file(HERE / "two-girder-deck-modes.vtu", points, [("quad", quads)], w)
    freqs = ", ".join(f"{v:.6f}" for v in f)
    (HERE / "two-girder-deck.yaml").write_text(
        "# Modes of a 20 m two-girder composite deck, computed by bridges/two-girder-deck.py\n"
        "# (a grillage independent of vbi's beam model) and stored as a mode file.\n"
        "name: two-girder-deck\n"
        "kind: modal\n"
        "description: >-\n"
        "  Simply supported 20 m two-girder steel-concrete deck, girders at y = +-1.75 m, the\n"
        "  12 lowest modes of a grillage (bridges/two-girder-deck.py), 2 % modal damping.\n"
        "file: two-girder-deck-modes.vtu\n"
        f"frequencies_hz: [{freqs}]\n"
        "damping: {ratio: 0.02}\n"
    )
    print("frequencies (Hz):", np.round(f, 3).tolist())
    inner = Y.size - 2  # slab strips between the girders: 2.625 m of slab
    EI = 2 * GIRDER["EI"] + E_SLAB * (Y[-1] - Y[0] - 2 * np.diff(Y)[0] / 2) * T_SLAB**3 / 12
    m = 2 * GIRDER["m"] + RHO * T_SLAB * (Y[-1] - Y[0] - np.diff(Y)[0])
    beam = np.pi / (2 * L**2) * np.sqrt(EI / m)
    print(f"first mode {f[0]:.4f} Hz, beam of the whole section {beam:.4f} Hz ({inner} strips)")


if __name__ == "__main__":
    main()
