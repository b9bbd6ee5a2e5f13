"""Rayleigh damping: the requested ratio exactly at the chosen modes, checked through the
modal damping φᵀCφ/(2ω) of the mass-normalised shapes."""

from __future__ import annotations

import numpy as np
import pytest

from vbi.bridge import build_bridge
from vbi.bridge.damping import modal_damping_ratios, rayleigh_from_ratio
from vbi.input import BeamSpec

SECTION = {"E": 3.5e10, "I": 1.3901, "mass_per_length": 18358.0}


def bridge_with(damping, spans=(25.0,), supports=("pinned", "pinned")):
    spec = BeamSpec(
        spans=spans, supports=supports, elements_per_span=30, section=SECTION, damping=damping
    )
    return build_bridge(spec)


def modal_ratios(bridge, n):
    modes = bridge.modes(n)
    phi = modes.shapes
    return np.diag(phi.T @ (bridge.C @ phi)) / (2 * modes.angular_frequencies)


@pytest.mark.parametrize(
    ("damping", "modes"),
    [
        ({"ratio": 0.03}, (1, 2)),
        ({"ratio": 0.05, "modes": [1, 3]}, (1, 3)),
        ({"ratio": 0.02, "modes": [4, 2]}, (2, 4)),
    ],
)
def test_ratio_is_exact_at_the_chosen_modes(damping, modes):
    bridge = bridge_with(damping, spans=(20.0, 30.0), supports=("pinned",) * 3)
    zeta = modal_ratios(bridge, 5)
    i, j = modes
    # exact up to the eigensolver's round-off
    assert zeta[i - 1] == pytest.approx(damping["ratio"], rel=1e-8)
    assert zeta[j - 1] == pytest.approx(damping["ratio"], rel=1e-8)
    # Rayleigh damping is below the ratio between the two modes and above it outside
    assert all(zeta[k] < damping["ratio"] for k in range(i, j - 1))
    assert zeta[j] > damping["ratio"]
    alpha, beta = bridge.rayleigh
    np.testing.assert_allclose(
        zeta, modal_damping_ratios(alpha, beta, bridge.modes(5).angular_frequencies), rtol=1e-9
    )


def test_rayleigh_formula_solves_the_two_equations():
    alpha, beta = rayleigh_from_ratio(0.04, 10.0, 70.0)
    np.testing.assert_allclose(modal_damping_ratios(alpha, beta, [10.0, 70.0]), 0.04, rtol=1e-14)
    with pytest.raises(ValueError, match="positive"):
        rayleigh_from_ratio(0.04, 0.0, 70.0)


def test_given_alpha_beta_and_no_damping():
    bridge = bridge_with({"alpha": 0.5, "beta": 2e-4})
    assert bridge.rayleigh == (0.5, 2e-4)
    assert abs(bridge.C - (0.5 * bridge.M + 2e-4 * bridge.K)).max() <= 1e-12 * abs(bridge.C).max()
    for none in (None, {"ratio": 0.0}):
        undamped = bridge_with(none)
        assert undamped.rayleigh == (0.0, 0.0)
        assert undamped.C.nnz == 0 and undamped.C.shape == undamped.K.shape


def test_a_damping_mode_beyond_the_mesh_is_an_error():
    spec = BeamSpec(
        spans=(25.0,),
        supports=("pinned", "pinned"),
        elements_per_span=1,
        section=SECTION,
        damping={"ratio": 0.02, "modes": [1, 3]},
    )
    with pytest.raises(ValueError, match="mode 3"):
        build_bridge(spec)
