"""Deterministic profile components, their sums, the tyre-envelope filter and the Road API."""

from __future__ import annotations

import time

import numpy as np
import pytest
from scipy.integrate import quad

from vbi.config import parse_yaml
from vbi.input import road_spec_from
from vbi.road import RoadExtent, build_road
from vbi.road.envelope import MovingAverage
from vbi.road.profiles import Box, CosineBump, Harmonic, Ramp, Step, Sum, Zero

EXT = RoadExtent(-20.0, 45.0, 0.0, 25.0)


def road_of(text: str, extent: RoadExtent = EXT, **kw):
    return build_road(road_spec_from(parse_yaml(text, "test.yaml")), extent, **kw)


def test_component_closed_forms():
    x = np.array([-5.0, 0.0, 1.0, 2.5, 3.0, 6.0])
    h = road_of("profile: harmonic\namplitude: 0.01\nwavelength: 4\nphase: 0.5\n")
    assert np.allclose(h.elevation(x), 0.01 * np.sin(2 * np.pi * x / 4 + 0.5), atol=1e-16)
    w = road_of("profile: harmonic\namplitude: 0.01\nwavelength: 4\nfrom: 1\nto: 5\n")
    assert np.allclose(w.elevation(x), [0, 0, 0, 0.01 * np.sin(np.pi * 0.75), 0, 0], atol=1e-16)
    assert w.elevation(2.0) == pytest.approx(0.01)
    s = road_of("profile: step\nat: 2.5\nheight: -0.03\n")
    assert np.array_equal(s.elevation(x), [0, 0, 0, -0.03, -0.03, -0.03])
    r = road_of("profile: ramp\nat: 1\nlength: 4\nheight: 0.02\n")
    assert np.allclose(r.elevation(x), [0, 0, 0, 0.0075, 0.01, 0.02])
    b = road_of("profile: bump\nat: 1\nlength: 4\nheight: 0.05\n")
    assert np.allclose(b.elevation(x), [0, 0, 0, 0.05 * (1 - np.cos(np.pi * 0.75)) / 2, 0.05, 0])
    p = road_of("profile: pothole\nat: 2\nlength: 1.5\ndepth: 0.04\n")
    assert np.array_equal(p.elevation(x), [0, 0, 0, -0.04, -0.04, 0])


def test_planks_sit_at_the_bridge_ends():
    """extent.bridge_start/bridge_end place the planks, centred ``offset`` from the ends."""
    spec = "profile: plank\nheight: 0.02\nlength: 0.4\nends: both\noffset: -0.5\n"
    road = road_of(spec, RoadExtent(-10, 40, 5, 30))
    x = np.array([4.29, 4.31, 4.69, 4.71, 29.29, 29.31, 29.69, 29.71, 15.0])
    assert np.array_equal(road.elevation(x), [0, 0.02, 0.02, 0, 0, 0.02, 0.02, 0, 0])
    entry = road_of("profile: plank\nheight: -0.01\nlength: 0.1\nends: entry\n")
    assert entry.elevation(0.0) == -0.01 and entry.elevation(25.0) == 0.0


PROFILES = [
    Harmonic(0.01, 3.0, 0.2),
    Harmonic(0.02, 2.0, 0.0, x_ref=1.0, start=1.0, end=6.0),
    Step(2.0, 0.03),
    Ramp(1.0, 2.5, -0.02),
    CosineBump(0.5, 3.0, 0.04),
    Box(1.0, 0.3, 0.025),
    Sum((Harmonic(0.01, 1.5), CosineBump(2.0, 1.0, -0.01), Step(4.0, 0.01))),
    Zero(),
]


@pytest.mark.parametrize("profile", PROFILES, ids=lambda p: type(p).__name__)
def test_slope_and_antiderivative_are_consistent(profile):
    """Central differences (h = 1e-6 m; truncation h²·r''' ≲ 1e-12) of the elevation equal
    the slope, and of the antiderivative equal the elevation, away from kinks and jumps; the
    antiderivative is continuous everywhere (it must be, for the envelope to be exact)."""
    x = np.random.default_rng(1).uniform(-3.0, 9.0, 400)
    corners = np.array([-3.0, 0.5, 1.0, 1.3, 2.0, 2.5, 3.5, 4.0, 6.0, 9.0])
    x = x[np.min(np.abs(x[:, None] - corners[None, :]), axis=1) > 1e-3]
    h = 1e-6
    fd = (profile.elevation(x + h) - profile.elevation(x - h)) / (2 * h)
    assert np.allclose(fd, profile.slope(x), rtol=0, atol=1e-7)
    fd_integral = (profile.integral(x + h) - profile.integral(x - h)) / (2 * h)
    assert np.allclose(fd_integral, profile.elevation(x), rtol=0, atol=1e-9)
    jump = profile.integral(corners + 1e-9) - profile.integral(corners - 1e-9)
    assert np.all(np.abs(jump) < 1e-9)


@pytest.mark.parametrize("ratio", [0.3, 0.5, 0.8, 1.0, 1.7, 3.0, 50.0])
def test_moving_average_of_a_harmonic_has_the_exact_attenuation(ratio):
    """Averaging a sin(2πx/λ) over L multiplies it by sin(πL/λ)/(πL/λ) (negative for
    λ < L < 2λ, zero at L = λ); the slope is the derivative of that. Exact to rounding."""
    window = 0.24
    wavelength = ratio * window
    road = road_of(
        f"profile: harmonic\namplitude: 0.01\nwavelength: {wavelength!r}\n"
        f"envelope: {{window: {window}}}\n"
    )
    x = np.linspace(-19.8, 44.8, 977)
    gain = np.sinc(window / wavelength)  # numpy's sinc(u) = sin(πu)/(πu)
    k = 2 * np.pi / wavelength
    assert np.allclose(road.elevation(x), gain * 0.01 * np.sin(k * x), rtol=0, atol=1e-14)
    assert np.allclose(road.slope(x), gain * 0.01 * k * np.cos(k * x), rtol=0, atol=1e-12)


def test_envelope_turns_a_step_into_a_ramp():
    road = road_of("profile: step\nat: 2\nheight: 0.03\nenvelope: {window: 0.4}\n")
    x = np.linspace(1.5, 2.5, 101)
    assert np.allclose(road.elevation(x), 0.03 * np.clip((x - 1.8) / 0.4, 0, 1), atol=1e-15)
    inside = (x > 1.81) & (x < 2.19)
    assert np.allclose(road.slope(x)[inside], 0.03 / 0.4)
    assert np.all(road.slope(x)[(x < 1.79) | (x > 2.21)] == 0)


def test_envelope_of_a_random_profile_against_quadrature():
    """The envelope of an ISO profile (through the spline's antiderivative) equals the mean of
    the unfiltered profile over the window computed by adaptive quadrature (tolerance 1e-12 m
    absolute, on elevations of ~ 5 mm; the generation grid's knots, every 0.02 m, are the
    quadrature's breakpoints, since the spline's third derivative jumps there)."""
    base = "profile: iso8608\nclass: C\nseed: 11\n"
    raw = road_of(base)
    env = road_of(base + "envelope: {window: 0.3}\n")
    for x in np.linspace(-19.0, 44.0, 23):
        knots = np.arange(np.ceil((x - 0.15) / 0.02), np.floor((x + 0.15) / 0.02) + 1) * 0.02
        mean = quad(raw.elevation, x - 0.15, x + 0.15, points=knots, epsabs=1e-15)[0] / 0.3
        assert env.elevation(x) == pytest.approx(mean, abs=1e-12)
    x = np.linspace(-19.0, 44.0, 501)
    expected = (raw.elevation(x + 0.15) - raw.elevation(x - 0.15)) / 0.3
    assert np.allclose(env.slope(x), expected, rtol=0, atol=1e-14)


def test_sum_of_components_is_the_sum_of_the_roads():
    parts = [
        "{profile: iso8608, class: B}",
        "{profile: bump, at: 3, length: 2, height: 0.03}",
        "{profile: plank, height: 0.015, length: 0.3}",
        "{profile: harmonic, amplitude: 0.002, wavelength: 7, from: -5, to: 30}",
    ]
    total = road_of("components: [" + ", ".join(parts) + "]\nseed: 9\n")
    x = np.linspace(-20, 45, 3001)
    alone = [road_of(f"components: [{p}]\nseed: 9\n") for p in parts]
    assert np.allclose(total.elevation(x), sum(r.elevation(x) for r in alone), atol=1e-15)
    assert np.allclose(total.slope(x), sum(r.slope(x) for r in alone), atol=1e-13)


def test_out_of_range_and_bad_tracks_are_errors():
    road = road_of("profile: smooth\n")
    with pytest.raises(ValueError, match=r"outside the road profile's range \[-20, 45\] m"):
        road.elevation(np.array([0.0, 45.5]))
    with pytest.raises(ValueError, match=r"x = -21 m"):
        road.slope(-21.0)
    with pytest.raises(ValueError, match="no road track 1"):
        road.elevation(0.0, 1)
    with pytest.raises(ValueError, match="integer"):
        road.elevation(0.0, 0.5)
    two = road_of("profile: smooth\n", RoadExtent(-20, 45, 0, 25, 2))
    with pytest.raises(ValueError, match=r"no road track 2: this road has 2 track\(s\)"):
        two.elevation([0.0, 1.0], [0, 2])
    assert road.elevation(45.0) == 0.0 and road.elevation(-20.0) == 0.0
    with pytest.raises(ValueError, match="x_start < x_end"):
        RoadExtent(5.0, 5.0, 0, 1)
    with pytest.raises(ValueError, match="n_tracks"):
        RoadExtent(0.0, 5.0, 0, 1, 3)


def test_shapes_scalars_and_speed():
    """Scalars give scalars, arrays keep their shape, and 10^5 points on a composite road
    with an envelope evaluate in well under a second (typically ~20 ms)."""
    road = road_of(
        "components: [{profile: iso8608, class: C}, {profile: plank, height: 0.02, "
        "length: 0.3}]\nseed: 2\nenvelope: {window: 0.24}\n",
        RoadExtent(-50, 100, 0, 50, 2),
    )
    assert np.ndim(road.elevation(1.0)) == 0 and isinstance(float(road.slope(1.0, 1)), float)
    grid = np.linspace(-50, 100, 60).reshape(3, 4, 5)
    assert road.elevation(grid).shape == (3, 4, 5)
    x = np.random.default_rng(0).uniform(-50, 100, 100_000)
    tracks = np.arange(x.size) % 2
    start = time.perf_counter()
    z, s = road.elevation(x, tracks), road.slope(x, tracks)
    assert time.perf_counter() - start < 1.0
    assert z.shape == s.shape == x.shape and np.all(np.isfinite(z))


def test_moving_average_needs_the_base_beyond_the_ends():
    """The envelope reads the base profile half a window beyond x; the built road covers it."""
    ma = MovingAverage(Box(0.0, 1.0, 0.01), 0.5)
    assert ma.elevation(np.array([0.0]))[0] == pytest.approx(0.005)
    road = road_of("profile: pothole\nat: -20\nlength: 0.5\ndepth: 0.02\nenvelope: {window: 1}\n")
    assert road.elevation(-20.0) == pytest.approx(-0.01)
