"""ISO 8608 random profiles: spectrum, mean square, class values, seeds and reproducibility."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.signal import welch

from vbi.config import parse_yaml
from vbi.input import road_spec_from
from vbi.road import RoadExtent, build_road, class_gd0
from vbi.road.iso8608 import amplitudes, band_power, generate, period_points, psd


def spec_of(text: str):
    return road_spec_from(parse_yaml(text, "test.yaml"))


def iso(cls="B", extra=""):
    return spec_of(f"profile: iso8608\nclass: {cls}\n{extra}")


# --------------------------------------------------------------------------- spectrum


@pytest.mark.parametrize(
    ("road_class", "waviness", "seed0"),
    [("B", 2.0, 0), ("B", 3.0, 100), ("D", 2.0, 200), ("D", 3.0, 300)],
)
def test_welch_psd_matches_target_over_the_band(road_class, waviness, seed0):
    """Welch PSD averaged over 12 seeds, in 1/3-octave bands, equals G_d(n) within 4 standard
    errors (estimated from the spread between seeds) plus 2 % for the estimator's own bias: the
    Hann window smooths the steep spectrum over ±2/T (T = 819 m segments), which for
    G ∝ n^-3 at the lowest band (n = 0.014) is ≈ w(w+1)/2 (0.6/(nT))² ≈ 1.5 %. Bands within
    3/T of the band limits are left out: there the estimator, not the profile, smears the
    sharp cut-off."""
    spec = iso(road_class, f"waviness: {waviness}\n")
    length, h, m = 4000.0, 0.05, 12
    x = np.arange(0.0, length, h)
    ratios = []
    for seed in range(seed0, seed0 + m):
        road = build_road(spec, RoadExtent(0.0, length, 0.0, length), seed=seed)
        f, p = welch(road.elevation(x), fs=1 / h, nperseg=2**14)
        keep = f > 0
        ratios.append(p[keep] / psd(f[keep], class_gd0(road_class), waviness))
    f = f[keep]
    ratios = np.array(ratios)
    df = f[1] - f[0]
    edges = 0.01 * 2 ** (np.arange(0, 30) / 3)
    checked = 0
    for lo, hi in itertools.pairwise(edges):
        band = (f >= max(lo, 0.01 + 3 * df)) & (f < min(hi, 4.0 - 3 * df))
        if not band.any():
            continue
        per_seed = ratios[:, band].mean(axis=1)
        mean, se = per_seed.mean(), per_seed.std(ddof=1) / np.sqrt(m)
        assert abs(mean - 1) < 4 * se + 0.02, (lo, mean, se)
        checked += 1
    assert checked >= 24  # 1/3-octave bands from 0.0126 to 4 cycle/m


def one_period(gd0, w, band, dx, seed):
    """Exactly one period of generated samples, starting at x = 0."""
    n = period_points(dx, band[0], 1)
    pad = 16  # generate() adds 16 points beyond each end of the range
    x, (z,) = generate(gd0, w, band, dx, (0.0, (n - 1 - 2 * pad) * dx), seed)
    assert z.size == n and x[pad] == 0.0
    return n, np.roll(z, -pad)


def test_full_period_spectrum_and_mean_square_are_exact():
    """Over one period the generated profile's discrete spectrum holds exactly the band power
    of each bin, and its mean square equals ∫ G_d over the band (Parseval)."""
    gd0, w, band, dx = 64e-6, 2.0, (0.01, 4.0), 0.02
    n, period = one_period(gd0, w, band, dx, np.random.SeedSequence(5))
    k, amp = amplitudes(n, dx, gd0, w, band)
    spectrum = np.abs(np.fft.rfft(period)) * 2 / n
    assert np.allclose(spectrum[k], amp, rtol=1e-9, atol=1e-15)
    assert np.all(np.delete(spectrum, k) < 1e-15)
    exact = quad(lambda f: psd(f, gd0, w), *band, limit=200)[0]
    assert np.mean(period**2) == pytest.approx(exact, rel=1e-9)
    assert band_power(*band, gd0, w) == pytest.approx(exact, rel=1e-12)


def test_ensemble_mean_square_equals_band_integral():
    """On a 300 m road (shorter than the longest waves' period, so one realisation's mean
    square scatters), the mean over 40 seeds of the mean square lies within 4 standard errors
    of ∫ G_d dn, the ensemble value at every x."""
    spec = iso("C")
    x = np.linspace(-100.0, 200.0, 6001)
    ms = [
        np.mean(build_road(spec, RoadExtent(-100, 200, 0, 100), seed=s).elevation(x) ** 2)
        for s in range(40)
    ]
    target = band_power(0.01, 4.0, class_gd0("C"), 2.0)
    assert abs(np.mean(ms) - target) < 4 * np.std(ms, ddof=1) / np.sqrt(len(ms))
    assert abs(np.mean(ms) / target - 1) < 0.25


def test_class_values():
    """ISO 8608: geometric means 16e-6 (A) ... 262144e-6 m³ (H), a factor 4 apart; the
    arithmetic convention takes the midpoint of the limits, e.g. B: (32 + 128)/2 = 80e-6."""
    assert class_gd0("A") == pytest.approx(16e-6)
    assert class_gd0("B") == pytest.approx(64e-6)
    assert class_gd0("H") == pytest.approx(262144e-6)
    assert class_gd0("B", "arithmetic") == pytest.approx((32e-6 + 128e-6) / 2)
    assert class_gd0("A", "arithmetic") == pytest.approx((8e-6 + 32e-6) / 2)
    road = build_road(iso("B", "class_value: arithmetic\nseed: 1\n"), RoadExtent(0, 50, 0, 50))
    ref = build_road(spec_of("profile: iso8608\ngd0: 80e-6\nseed: 1\n"), RoadExtent(0, 50, 0, 50))
    x = np.linspace(0, 50, 101)
    # the two gd0 differ in the last bit (80e-6 against (32e-6 + 128e-6) / 2): round-off only
    assert np.allclose(road.elevation(x), ref.elevation(x), rtol=1e-12, atol=1e-15)


def test_band_and_waviness_keys():
    """A narrow band holds only its own power; the mean square follows ∫ G_d over it."""
    spec = iso("C", "band: [0.5, 1.0]\nwaviness: 2.5\ndx: 0.05\nseed: 3\n")
    _, period = one_period(class_gd0("C"), 2.5, (0.5, 1.0), 0.05, np.random.SeedSequence(3))
    assert np.mean(period**2) == pytest.approx(band_power(0.5, 1.0, 256e-6, 2.5), rel=1e-9)
    road = build_road(spec, RoadExtent(0, 100, 0, 100))
    f, p = welch(road.elevation(np.arange(0, 100, 0.05)), fs=20, nperseg=1024)
    assert p[(f < 0.3) | (f > 1.3)].max() < 1e-3 * p.max()


# --------------------------------------------------------------------------- seeds


def test_same_seed_same_profile_to_the_bit_and_different_seed_differs():
    ext = RoadExtent(-30, 60, 0, 30)
    x = np.linspace(-30, 60, 5001)
    a = build_road(iso("B", "seed: 7\n"), ext).elevation(x)
    b = build_road(iso("B", "seed: 7\n"), ext).elevation(x)
    c = build_road(iso("B", "seed: 8\n"), ext).elevation(x)
    assert np.array_equal(a, b)
    assert not np.allclose(a, c)
    assert np.corrcoef(a, c)[0, 1] < 0.5


def test_seed_argument_overrides_spec_and_is_recorded():
    ext = RoadExtent(0, 40, 0, 40)
    x = np.linspace(0, 40, 401)
    r = build_road(iso("B", "seed: 7\n"), ext, seed=9)
    assert r.seed_entropy == 9
    assert np.array_equal(r.elevation(x), build_road(iso("B"), ext, seed=9).elevation(x))
    fresh = build_road(iso("B"), ext)
    assert isinstance(fresh.seed_entropy, int) and fresh.seed_entropy > 2**32
    again = build_road(iso("B"), ext, seed=fresh.seed_entropy)
    assert np.array_equal(fresh.elevation(x), again.elevation(x))
    smooth = build_road(spec_of("profile: smooth\nseed: 3\n"), ext)
    assert smooth.seed_entropy is None


def test_child_seed_from_a_batch_equals_the_same_seed_used_alone():
    """Children of a study's SeedSequence, used in any order, give the same roads as each child
    re-created alone, and as the integer recorded in seed_entropy."""
    spec, ext = iso("C"), RoadExtent(-20, 45, 0, 25)
    x = np.linspace(-20, 45, 3001)
    children = np.random.SeedSequence(2024).spawn(5)
    batch = {k: build_road(spec, ext, seed=children[k]) for k in (4, 1, 3, 0, 2)}
    alone = build_road(spec, ext, seed=np.random.SeedSequence(2024).spawn(5)[3])
    assert np.array_equal(batch[3].elevation(x), alone.elevation(x))
    assert alone.seed_entropy == batch[3].seed_entropy
    replay = build_road(spec, ext, seed=alone.seed_entropy)
    assert np.array_equal(replay.elevation(x), alone.elevation(x))
    assert not np.allclose(batch[3].elevation(x), batch[2].elevation(x))
    root = build_road(spec, ext, seed=np.random.SeedSequence(2024))
    assert root.seed_entropy == 2024
    assert np.array_equal(root.elevation(x), build_road(spec, ext, seed=2024).elevation(x))


def test_profile_does_not_depend_on_the_extent():
    """The grid is anchored at x = 0 and the period fixed (1 km) for roads shorter than it: a
    longer approach does not change the profile on the bridge."""
    spec = iso("B", "seed: 4\n")
    x = np.linspace(0, 25, 1001)
    short = build_road(spec, RoadExtent(-10, 35, 0, 25)).elevation(x)
    long = build_road(spec, RoadExtent(-200, 300, 0, 25)).elevation(x)
    assert np.allclose(short, long, rtol=0, atol=1e-12)


def test_regression_values_for_seed_7():
    """Frozen values: a change in the generator or in numpy's PCG64 stream shows up here."""
    road = build_road(iso("B", "seed: 7\n"), RoadExtent(0, 30, 0, 30))
    got = road.elevation(np.array([0.0, 7.5, 12.34, 30.0]))
    expected = REGRESSION_SEED_7
    assert np.allclose(got, expected, rtol=1e-10, atol=0)


REGRESSION_SEED_7 = [
    0.00332526985353159,
    0.0075889906020551665,
    0.011628993164680442,
    0.004221556311985626,
]


# --------------------------------------------------------------------------- consistency


def test_slope_is_the_derivative_of_the_elevation():
    """Central differences of the elevation (h = 1e-5 m, truncation ~ h² r''' ≈ 1e-10) equal
    the slope returned, and the elevation equals the spline through the generated samples."""
    road = build_road(iso("D", "seed: 2\n"), RoadExtent(0, 20, 0, 20))
    x = np.random.default_rng(0).uniform(0.1, 19.9, 500)
    h = 1e-5
    fd = (road.elevation(x + h) - road.elevation(x - h)) / (2 * h)
    scale = np.abs(road.slope(x)).max()
    assert np.max(np.abs(fd - road.slope(x))) < 1e-6 * scale
    grid = np.arange(0, 401) * 0.02
    n = period_points(0.02, 0.01, 1)
    _, (z,) = generate(1024e-6, 2.0, (0.01, 4.0), 0.02, (0, 20), _seed_of(road))
    assert np.allclose(road.elevation(grid), z[16 : 16 + 401], rtol=0, atol=1e-15)
    assert n == 50000


def _seed_of(road):
    return np.random.SeedSequence(road.seed_entropy, spawn_key=(0,))


def test_spline_evaluation_equals_scipy_to_the_bit():
    """SplineProfile evaluates its spline itself (sharing intervals and powers of s between
    runs at the same wheel positions): bit for bit scipy's PPoly, at knots and ends too."""
    from vbi.road.profiles import SplineProfile

    rng = np.random.default_rng(3)
    x = np.arange(-300, 2400) * 0.05
    profiles = [SplineProfile(x, rng.normal(size=x.size) * 1e-3) for _ in range(2)]
    q = np.concatenate(
        [rng.uniform(x[0], x[-1], 5000), x, np.nextafter(x[:-1], np.inf), x[1:] - 1e-15]
    )
    q = q[(q >= x[0]) & (q <= x[-1])]
    for p in profiles:  # the second profile reuses the first one's intervals
        np.testing.assert_array_equal(p.elevation(q), p._r(q))
        np.testing.assert_array_equal(p.slope(q), p._dr(q))
