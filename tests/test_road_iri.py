"""The International Roughness Index against closed forms and the literature."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import quad

from vbi.config import parse_yaml
from vbi.input import road_spec_from
from vbi.road import RoadExtent, build_road, class_gd0, iri, iri_of_samples
from vbi.road.iso8608 import psd

# The golden car (Sayers 1995, TRR 1501), per unit sprung mass, derived here independently of
# vbi.road.iri: with D = k2 + c s, the sprung mass gives Zs (s² + D) = D Zu, the unsprung one
# (μ s² + k1) Zu + s² Zs = k1 Y, and the stroke rate is s (Zs − Zu) = −s³ Zu / (s² + D).
K1, K2, C, MU = 653.0, 63.3, 6.0, 0.15
V = 80 / 3.6  # m/s
BASE = 0.25  # m, moving-average base length


def stroke_rate_gain(n):
    """|(ż_s − ż_u)/y| (1/s) at spatial frequency n (cycle/m), steady state at 80 km/h."""
    s = 2j * np.pi * n * V
    d = K2 + C * s
    zu = K1 / (MU * s**2 + K1 + s**2 * d / (s**2 + d))
    return np.abs(-(s**3) * zu / (s**2 + d))


def closed_form_iri(amplitude, wavelength):
    """IRI (m/km) of y = a sin(2πx/λ): the moving average scales a by sinc(b/λ), the stroke
    rate is a sinusoid of amplitude a·sinc·|H|, whose mean absolute value is 2/π of it."""
    n = 1 / wavelength
    return 1000 * (2 / np.pi) * amplitude * abs(np.sinc(BASE * n)) * stroke_rate_gain(n) / V


def sine(amplitude, wavelength, length, step, phase=0.3):
    x = np.arange(0.0, length + step / 2, step)
    return amplitude * np.sin(2 * np.pi * x / wavelength + phase)


@pytest.mark.parametrize("wavelength", [1.0, 2.0, 5.0, 10.0])
def test_iri_of_a_sinusoid_matches_the_golden_car_frequency_response(wavelength):
    """Over 1 km sampled every 0.0125 m: the start-up transient (the car starts on the mean
    slope of the first 11 m, not in steady state) adds O(1/L), ≤ 0.15 % here; the
    discretisation O(step²) ≤ 0.06 % (both measured below); tolerance 0.3 %."""
    got = iri_of_samples(sine(0.002, wavelength, 1000.0, 0.0125), 0.0125)
    assert got == pytest.approx(closed_form_iri(0.002, wavelength), rel=3e-3)


def test_iri_discretisation_converges_at_second_order():
    """Successive differences of the IRI of a 1 m sinusoid as the step halves fall as step²
    (piecewise-linear input and stroke rate between samples)."""
    steps = np.array([0.05, 0.025, 0.0125, 0.00625])
    values = [iri_of_samples(sine(0.002, 1.0, 200.0, h), h) for h in steps]
    rate = np.polyfit(np.log(steps[:-1]), np.log(np.abs(np.diff(values))), 1)[0]
    assert 1.9 < rate < 2.1


def test_start_up_transient_decays_as_one_over_length():
    """For a 20 m wave (the body-bounce range, slowest to settle) the error against the steady
    state falls as 1/L: lengths are whole numbers of half-waves, so only the transient is left."""
    lengths = np.array([500.0, 1000.0, 2000.0])
    exact = closed_form_iri(0.002, 20.0)
    errors = [abs(iri_of_samples(sine(0.002, 20.0, L, 0.05), 0.05) - exact) for L in lengths]
    slope = np.polyfit(np.log(lengths), np.log(errors), 1)[0]
    assert -1.1 < slope < -0.9


def iso_road(road_class, seed, length=1000.0):
    spec = road_spec_from(parse_yaml(f"profile: iso8608\nclass: {road_class}\n"))
    return build_road(spec, RoadExtent(0, length, 0, length), seed=seed)


def test_iri_of_iso_profiles_matches_the_spectral_prediction():
    """For a Gaussian profile the stroke rate is Gaussian, so E|ż_s − ż_u| = √(2/π) σ with
    σ² = ∫ |H(n)|² sinc²(b n) G_d(n) dn: E[IRI] = 1000 √(2/π) σ / v. The mean over 8 seeds of
    1 km roads lies within 4 standard errors (their spread) + 0.5 % (discretisation and
    transient) of it."""
    gd0 = class_gd0("B")
    variance = quad(
        lambda n: stroke_rate_gain(n) ** 2 * np.sinc(BASE * n) ** 2 * psd(n, gd0),
        0.01, 4.0, points=[0.1, 0.5, 1.0, 2.0], limit=400,
    )[0]  # fmt: skip
    predicted = 1000 * np.sqrt(2 / np.pi) * np.sqrt(variance) / V
    values = np.array([iri(iso_road("B", seed)) for seed in range(8)])
    se = values.std(ddof=1) / np.sqrt(values.size)
    assert abs(values.mean() - predicted) < 4 * se + 5e-3 * predicted
    assert predicted == pytest.approx(4.345, abs=0.01)  # m/km, for class B


def test_iri_of_known_classes_lands_in_the_literature_range():
    """Literature ranges (approximate): ISO class A is representative of good and average
    motorways and first-class roads, classes B–C of low-quality paved roads (Múčka 2018,
    "Simulated road profiles according to ISO 8608 in vibration analysis", J. Test. Eval.
    46(1)); on the IRI scale of Sayers, Gillespie & Paterson (1986, World Bank Technical
    Paper 46) new and good pavements lie at about 1–3.5 m/km, damaged pavements at about
    4–11 m/km. IRI scales with √G_d(n0), so class C (16 × class A's G_d) has exactly 4 × its
    IRI for the same phases."""
    a = iri(iso_road("A", 3))
    c = iri(iso_road("C", 3))
    assert 1.0 < a < 3.5
    assert 4.0 < c < 11.0
    assert c == pytest.approx(4 * a, rel=1e-9)


def test_iri_of_a_road_and_of_its_samples_agree_and_short_profiles_fail():
    road = iso_road("C", 1, length=120.0)
    x = np.arange(0, 120.0 + 1e-9, 0.025)
    assert iri(road) == pytest.approx(iri_of_samples(road.elevation(x), 0.025), rel=1e-12)
    smooth = build_road(road_spec_from(parse_yaml("profile: smooth")), RoadExtent(0, 50, 0, 50))
    assert iri(smooth) == 0.0
    with pytest.raises(ValueError, match="too short"):
        iri_of_samples(np.zeros(8), 0.025)
