"""A deterministic component under one wheel track only (``track: left | right``) on a road
whose tracks are otherwise alike or a coherent random pair."""

from __future__ import annotations

import numpy as np
import pytest

from vbi.config import parse_yaml
from vbi.errors import InputError
from vbi.input import road_spec_from
from vbi.road import RoadExtent, build_road
from vbi.road.model import track_count

X = np.linspace(-9.0, 39.0, 2001)


def road(text: str, n_tracks: int = 2):
    spec = road_spec_from(parse_yaml(text, "test.yaml"))
    return spec, build_road(spec, RoadExtent(-10.0, 40.0, 0.0, 25.0, n_tracks))


def test_a_step_under_the_right_track_only():
    spec, r = road("components: [{profile: step, at: 12.5, height: 0.03, track: right}]")
    assert track_count(spec) == 2
    assert np.all(r.elevation(X, 0) == 0.0)
    assert np.array_equal(r.elevation(X, 1), np.where(X >= 12.5, 0.03, 0.0))
    # a planar vehicle runs on the left track: it sees none of it
    _, planar = road("components: [{profile: step, at: 12.5, height: 0.03, track: right}]", 1)
    assert np.all(planar.elevation(X, 0) == 0.0)


def test_the_step_adds_to_a_coherent_pair_without_changing_it():
    pair = "{profile: iso8608, class: C}"
    coherence = "coherence: {separation: 1.8}\nseed: 7\n"
    _, plain = road(f"components: [{pair}]\n{coherence}")
    _, stepped = road(
        f"components: [{pair}, {{profile: bump, at: 12.0, length: 0.5, height: 0.03, "
        f"track: right}}]\n{coherence}"
    )
    left, right = plain.elevation(X, 0), plain.elevation(X, 1)
    assert not np.allclose(left, right)  # a pair, correlated but not identical
    assert np.array_equal(stepped.elevation(X, 0), left)
    bump = stepped.elevation(X, 1) - right
    inside = (X > 12.0) & (X < 12.5)
    assert np.all(bump[~inside] == pytest.approx(0.0, abs=1e-15))
    cosine = 0.015 * (1.0 - np.cos(2.0 * np.pi * (X - 12.0) / 0.5))
    assert bump[inside] == pytest.approx(cosine[inside], abs=1e-12)


def test_track_is_refused_where_the_tracks_are_given_apart():
    with pytest.raises(InputError, match="'track' is for a road whose tracks are alike"):
        road(
            "left: {profile: smooth}\n"
            "right: {components: [{profile: step, at: 3.0, height: 0.01, track: right}]}"
        )
    with pytest.raises(InputError, match="must be 'left' or 'right'"):
        road("components: [{profile: step, at: 3.0, height: 0.01, track: middle}]")
