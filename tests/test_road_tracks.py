"""Two wheel tracks: the isotropic coherence model and the generated left/right pairs."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.signal import csd, welch

from vbi.config import parse_yaml
from vbi.input import road_spec_from
from vbi.road import RoadExtent, build_road, class_gd0
from vbi.road.iso8608 import psd
from vbi.road.tracks import isotropic_coherence


def spec_of(text: str):
    return road_spec_from(parse_yaml(text, "test.yaml"))


@pytest.mark.parametrize("waviness", [2.0, 2.5, 3.0])
@pytest.mark.parametrize("n", [0.005, 0.03, 0.1, 0.3, 1.0])
def test_isotropic_coherence_against_the_2d_spectrum_integral(waviness, n):
    """Independent check of the closed form: for an isotropic surface whose 2D spectrum is
    S(κ) ∝ κ^-(w+1), the coherency of tracks B apart is the ratio of
    ∫ S(√(n² + m²)) cos(2π m B) dm to ∫ S(√(n² + m²)) dm (m over the real line), computed here
    by adaptive quadrature (QAWF for the Fourier integral), in the scaled variable t = m/n:
    ∫ (1 + t²)^-(w+1)/2 cos(2π n B t) dt / ∫ (1 + t²)^-(w+1)/2 dt."""
    b = 1.8

    def s2(t):
        return (1 + t**2) ** (-(waviness + 1) / 2)

    cross = quad(s2, 0, np.inf, weight="cos", wvar=2 * np.pi * n * b, limlst=200)[0]
    auto = quad(s2, 0, np.inf)[0]
    assert isotropic_coherence(n, b, waviness) == pytest.approx(cross / auto, rel=1e-6, abs=1e-9)


def test_isotropic_coherence_limits():
    """ρ → 1 for long waves (n B → 0), ρ(0) = 1, and ρ = 2πnB K1(2πnB) for w = 2."""
    from scipy.special import k1

    n = np.array([0.0, 1e-6, 0.05, 0.4])
    rho = isotropic_coherence(n, 1.8, 2.0)
    assert rho[0] == 1.0 and rho[1] == pytest.approx(1.0, abs=1e-8)
    arg = 2 * np.pi * n[2:] * 1.8
    assert np.allclose(rho[2:], arg * k1(arg), rtol=1e-12)
    assert np.all(np.diff(isotropic_coherence(np.linspace(0, 5, 200), 1.8, 2.0)) <= 0)


@pytest.mark.parametrize(("waviness", "separation", "seed0"), [(2.0, 1.8, 0), (3.0, 1.0, 50)])
def test_generated_pair_reproduces_the_target_coherence(waviness, separation, seed0):
    """Magnitude-squared coherence estimated from cross- and auto-spectra averaged over 12
    seeds (ν ≈ 216 segments) equals ρ² plus the estimator's bias (1 − ρ²)²/ν (Carter, Knapp &
    Nuttall 1973), band by band, within 0.05: the band means' standard deviation is
    ≤ sqrt(2/ν)·ρ(1 − ρ²)/sqrt(bins/2) ≤ 0.015, so 0.05 is over 3 of them. The right track
    has the target PSD too."""
    spec = spec_of(
        f"profile: iso8608\nclass: C\nwaviness: {waviness}\n"
        f"coherence: {{model: isotropic, separation: {separation}}}\n"
    )
    h, length = 0.05, 2000.0
    x = np.arange(0, length, h)
    pxy = pxx = pyy = 0.0
    segments = 0
    for seed in range(seed0, seed0 + 12):
        road = build_road(spec, RoadExtent(0, length, 0, length, 2), seed=seed)
        left, right = road.elevation(x, 0), road.elevation(x, 1)
        f, c = csd(left, right, fs=1 / h, nperseg=4096)
        pxy = pxy + c
        pxx = pxx + welch(left, fs=1 / h, nperseg=4096)[1]
        pyy = pyy + welch(right, fs=1 / h, nperseg=4096)[1]
        segments += (x.size - 4096) // 2048 + 1
    gamma2 = np.abs(pxy) ** 2 / (pxx * pyy)
    rho2 = isotropic_coherence(f, separation, waviness) ** 2
    expected = rho2 + (1 - rho2) ** 2 / segments
    for lo, hi in [(0.015, 0.03), (0.03, 0.06), (0.06, 0.12), (0.12, 0.25), (0.25, 0.5),
                   (0.5, 1.0), (1.0, 2.0), (2.0, 3.9)]:  # fmt: skip
        band = (f >= lo) & (f < hi)
        assert abs(gamma2[band].mean() - expected[band].mean()) < 0.05, (lo, hi)
    mid = (f > 0.05) & (f < 3.9)
    target = psd(f[mid], class_gd0("C"), waviness) * 12
    assert np.mean(pyy[mid] / target) == pytest.approx(1.0, abs=0.03)
    assert np.mean(pxx[mid] / target) == pytest.approx(1.0, abs=0.03)


def test_left_track_of_a_pair_is_the_single_track_profile():
    """The coherent pair's left track is, to the bit, what a planar vehicle gets (track 0 of
    the same spec and seed with one track)."""
    spec = spec_of("profile: iso8608\nclass: B\nseed: 5\ncoherence: {separation: 2.0}\n")
    x = np.linspace(-20, 60, 4001)
    pair = build_road(spec, RoadExtent(-20, 60, 0, 40, 2))
    single = build_road(spec, RoadExtent(-20, 60, 0, 40, 1))
    assert np.array_equal(pair.elevation(x, 0), single.elevation(x))
    assert not np.allclose(pair.elevation(x, 1), pair.elevation(x, 0))


def test_single_track_spec_gives_identical_tracks():
    spec = spec_of(
        "components: [{profile: iso8608, class: B}, {profile: bump, at: 5, length: 1, "
        "height: 0.05}]\nseed: 1\nenvelope: {window: 0.24}\n"
    )
    x = np.linspace(-10, 30, 2001)
    road = build_road(spec, RoadExtent(-10, 30, 0, 20, 2))
    assert road.n_tracks == 2
    assert np.array_equal(road.elevation(x, 0), road.elevation(x, 1))
    assert np.array_equal(road.slope(x, 0), road.slope(x, 1))


def test_left_and_right_given_separately():
    spec = spec_of(
        "left: {profile: harmonic, amplitude: 0.01, wavelength: 4}\n"
        "right: {components: [{profile: iso8608, class: A}, "
        "{profile: step, at: 3, height: 0.02}], envelope: {window: 0.2}}\nseed: 3\n"
    )
    x = np.linspace(0, 20, 801)
    road = build_road(spec, RoadExtent(0, 20, 0, 20, 2))
    assert np.allclose(road.elevation(x, 0), 0.01 * np.sin(2 * np.pi * x / 4), atol=1e-15)
    right = road.elevation(x, 1)
    assert right[x > 10].std() < 0.01  # class A: mm-scale roughness on a 20 mm step
    assert abs(np.mean(right[x > 4]) - np.mean(right[x < 2]) - 0.02) < 0.01
    # a planar vehicle on this road sees the left track
    planar = build_road(spec, RoadExtent(0, 20, 0, 20, 1))
    assert np.array_equal(planar.elevation(x), road.elevation(x, 0))
    # track arrays broadcast with x
    both = road.elevation(np.stack([x, x]), np.array([[0], [1]]))
    assert np.array_equal(both[1], right)
