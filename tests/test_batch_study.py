"""Study files: ranges, expansion, draws, seeds, validation with file and key path (#8)."""

from __future__ import annotations

import numpy as np
import pytest

from vbi.batch import load_study, run_seed
from vbi.batch.seeds import draw_generator
from vbi.cli import main
from vbi.config import parse_yaml
from vbi.errors import InputError

BASE = """\
base:
  name: base
  bridge: ss-25m
  vehicles: [{model: 2-axle-rigid, speed: 20.0, start: -8.0}]
  road: {profile: iso8608, class: B}
  solver: {dt: 2.0e-3}
"""


def study(tmp_path, text, name="s.yaml"):
    f = tmp_path / name
    f.write_text(text)
    return load_study(str(f))


def errors(tmp_path, text) -> list[str]:
    with pytest.raises(InputError) as info:
        study(tmp_path, text)
    return [str(p) for p in info.value.problems]


def test_ranges_include_both_ends_and_the_grid_is_cartesian(tmp_path):
    s = study(
        tmp_path,
        "name: g\n" + BASE + "sweep:\n  vehicles[0].speed: {from: 10, to: 30, step: 5}\n"
        "  road.class: [A, B]\n  vehicles[0].start: {from: -12, to: -8, num: 3}\nrepeats: 2\n",
    )
    speeds = dict((k, v) for k, _, v in s.sweep)["vehicles[0].speed"]
    assert speeds == (10.0, 15.0, 20.0, 25.0, 30.0)
    assert dict((k, v) for k, _, v in s.sweep)["vehicles[0].start"] == (-12.0, -10.0, -8.0)
    assert (s.n_grid, s.n_draws, s.n_runs) == (30, 1, 60)
    # index = g * repeats + r, last grid key fastest
    assert s.values(0, 1) == {
        "vehicles[0].speed": 10.0,
        "road.class": "A",
        "vehicles[0].start": -12.0,
    }
    assert s.values(1, 1) == s.values(0, 1)
    assert s.values(2, 1)["vehicles[0].start"] == -10.0
    assert s.values(6, 1) == {
        "vehicles[0].speed": 10.0,
        "road.class": "B",
        "vehicles[0].start": -12.0,
    }
    assert s.values(59, 1) == {
        "vehicles[0].speed": 30.0,
        "road.class": "B",
        "vehicles[0].start": -8.0,
    }
    data = s.case_data(59, 1)
    assert data["vehicles"][0]["speed"] == 30.0 and data["road"]["class"] == "B"
    assert isinstance(data["bridge"], dict) and data["bridge"]["spans"] == [25.0]  # inlined
    assert data["name"] == "g-59"


def test_a_key_inside_a_library_bridge_inlines_it(tmp_path):
    s = study(tmp_path, "name: g\n" + BASE + "sweep:\n  bridge.elements_per_span: [10, 20]\n")
    data = s.case_data(1, 0)
    assert data["bridge"]["elements_per_span"] == 20
    assert data["bridge"]["section"]["E"] == 3.5e10  # the rest of ss-25m
    swap = study(tmp_path, "name: g\n" + BASE + "sweep:\n  bridge: [ss-15m, ss-40m]\n")
    assert swap.case_data(1, 0)["bridge"]["spans"] == [40.0]


def test_random_draws_depend_on_the_draw_alone_and_respect_bounds(tmp_path):
    text = (
        "name: r\n" + BASE + "sweep:\n  road.class: [A, B]\n"
        "random:\n  draws: 50\n  keys:\n"
        "    vehicles[0].speed: {distribution: normal, mean: 22, std: 6, low: 15, high: 30}\n"
        "    vehicles[0].start: {distribution: uniform, low: -12, high: -8}\n"
        "    vehicles[0].model: {distribution: choice, values: [2-axle-rigid, 3-axle-rigid]}\n"
        "repeats: 3\nseed: 5\n"
    )
    s = study(tmp_path, text)
    assert s.n_runs == 2 * 50 * 3
    draws = [s.values(i, 5) for i in range(0, 150, 3)]
    speeds = np.array([d["vehicles[0].speed"] for d in draws])
    assert speeds.min() >= 15 and speeds.max() <= 30 and speeds.std() > 2
    # the same draw at the other grid point and at another repeat: same values
    for d in range(50):
        a, b, c = s.values(d * 3, 5), s.values(d * 3 + 2, 5), s.values(150 + d * 3, 5)
        assert a == b
        assert {k: v for k, v in a.items() if k != "road.class"} == {
            k: v for k, v in c.items() if k != "road.class"
        }
    assert {d["vehicles[0].model"] for d in draws} == {"2-axle-rigid", "3-axle-rigid"}
    # reproducible from the seed alone
    again = draw_generator(5, 7)
    expected = s.random.keys["vehicles[0].speed"].draw(again)
    assert s.values(21, 5)["vehicles[0].speed"] == expected


def test_lognormal_has_the_stated_mean_and_std():
    from vbi.input.distributions import LogNormal

    dist = LogNormal(distribution="lognormal", mean=20.0, std=5.0)
    rng = np.random.default_rng(1)
    x = np.array([dist.draw(rng) for _ in range(40000)])
    # sample mean and std: standard errors 5/200 = 0.025 and about 0.04
    assert x.mean() == pytest.approx(20.0, abs=0.1)
    assert x.std() == pytest.approx(5.0, abs=0.2)


def test_run_seed_is_the_index_th_spawned_child():
    children = np.random.SeedSequence(2026).spawn(40)
    for i in (0, 1, 17, 39):
        a, b = run_seed(2026, i).generate_state(8), children[i].generate_state(8)
        np.testing.assert_array_equal(a, b)
    assert not np.array_equal(
        run_seed(2026, 1).generate_state(4), run_seed(2026, 2).generate_state(4)
    )


def test_digest_ignores_description_and_sees_values(tmp_path):
    text = "name: g\n" + BASE + "sweep:\n  vehicles[0].speed: [10, 20]\nseed: 3\n"
    a = study(tmp_path, text)
    b = study(tmp_path, "description: other words\n" + text)
    c = study(tmp_path, text.replace("[10, 20]", "[10, 21]"))
    d = study(tmp_path, text.replace("seed: 3", "seed: 4"))
    assert a.digest == b.digest
    assert len({a.digest, c.digest, d.digest}) == 3


def test_base_path_resolves_against_the_study_file(tmp_path):
    (tmp_path / "cases").mkdir()
    (tmp_path / "cases" / "base.yaml").write_text(
        "name: b\nbridge: ss-25m\nvehicles: [{model: 2-axle-rigid, speed: 20.0, start: -8.0}]\n"
    )
    (tmp_path / "studies").mkdir()
    s = study(
        tmp_path,
        "name: p\nbase: ../cases/base.yaml\nsweep:\n  vehicles[0].speed: [10, 15]\n",
        "studies/p.yaml",
    )
    assert s.base.source.endswith("base.yaml") and s.n_runs == 2
    (msg,) = errors(tmp_path, "name: p\nbase: nowhere.yaml\nsweep: {road.class: [A]}\n")
    assert "s.yaml: base: no case file 'nowhere.yaml' (relative to the study file)" in msg


def test_errors_name_file_key_path_and_value(tmp_path):
    msgs = errors(
        tmp_path,
        "name: e\n" + BASE + "sweep:\n  vehicles[0].speed: [10, -5]\n"
        "  vehicles[0].sped: [1]\n  road.seed: [1, 2]\n  road.class: {from: 1, to: 0, step: 1}\n"
        "  bridge: [ss-25m, ss-99m]\nrepeats: 0\n",
    )
    joined = "\n".join(msgs)
    assert "s.yaml: repeats: must be a positive integer, got 0" in joined
    msgs = errors(
        tmp_path,
        "name: e\n" + BASE + "sweep:\n  vehicles[0].speed: [10, -5]\n"
        "  vehicles[0].sped: [1]\n  road.seed: [1, 2]\n  road.class: {from: 1, to: 0, step: 1}\n"
        "  bridge: [ss-25m, ss-99m]\n",
    )
    joined = "\n".join(msgs)
    assert (
        "s.yaml: sweep.vehicles[0].speed[1]: -5 makes an invalid case: vehicles[0].speed: "
        "must be > 0 m/s, got -5.0" in joined
    )
    assert (
        "sweep.vehicles[0].sped[0]: 1 makes an invalid case: vehicles[0].sped: unknown key"
        in joined
    )
    assert "sweep.road.seed: road seeds come from the study 'seed'" in joined
    assert "sweep.road.class: 'to' (0.0) is below 'from' (1.0)" in joined
    assert (
        "sweep.bridge[1]: \"ss-99m\" makes an invalid case: bridge: no bridge named 'ss-99m'"
        in joined
    )
    assert sum("sweep.road.seed" in m for m in msgs) == 1


def test_random_spec_errors(tmp_path):
    msgs = errors(
        tmp_path,
        "name: e\n" + BASE + "random:\n  draws: 3\n  keys:\n"
        "    vehicles[0].speed: {distribution: normal, mean: 20, std: -1}\n"
        "    vehicles[0].start: {distribution: gamma, k: 2}\n",
    )
    joined = "\n".join(msgs)
    assert "random.keys.vehicles[0].speed.std: must be > 0, got -1.0" in joined
    assert msgs[-1].endswith(
        "random.keys.vehicles[0].start.distribution: must be 'uniform', 'normal', 'lognormal', "
        "'mixture' or 'choice', got 'gamma' (line 12)"
    )


def test_random_key_without_a_distribution(tmp_path):
    msgs = errors(
        tmp_path,
        "name: e\n" + BASE + "random:\n  draws: 3\n  keys:\n"
        "    vehicles[0].speed: {low: 10, high: 20}\n",
    )
    assert any(
        "random.keys.vehicles[0].speed: required key 'distribution' is missing" in m for m in msgs
    ), msgs


def test_vbi_validate_knows_study_files(tmp_path, capsys):
    f = tmp_path / "s.yaml"
    f.write_text("name: v\n" + BASE + "sweep:\n  vehicles[0].speed: [10, 20]\n")
    assert main(["validate", str(f)]) == 0
    assert "ok (study)" in capsys.readouterr().out
    assert main(["validate", "cases/studies/daf-speed-5-axle.yaml"]) == 0
    s = load_study("cases/studies/daf-speed-5-axle.yaml")
    assert s.n_runs == 3 * 2 * 6 * 20
    assert parse_yaml("base: {}\nsweep: {}\n").data  # detection needs only the two keys


def test_studies_and_traffic_draw_from_one_distribution_module():
    """One set of distribution specs and one sampler (inversion) for study keys and traffic
    properties; a uniform key draws what ``rng.uniform`` draws (its stream is kept)."""
    import typing

    from scipy import stats

    from vbi.batch.study import Distribution as StudyKind
    from vbi.input import distributions as shared
    from vbi.traffic.spec import Distribution as TrafficKind

    def kinds(annotated):
        return set(typing.get_args(typing.get_args(annotated)[0]))

    common = kinds(StudyKind) & kinds(TrafficKind)
    assert {shared.Uniform, shared.Normal, shared.LogNormal, shared.Mixture} <= common
    dist = shared.Normal(distribution="normal", mean=22.0, std=6.0, low=15.0, high=30.0)
    rng, twin = np.random.default_rng(3), np.random.default_rng(3)
    x = np.array([dist.draw(rng) for _ in range(4000)])
    np.testing.assert_array_equal(x, dist.marginal().ppf(twin.random(4000)))  # inversion
    law = stats.truncnorm((15 - 22) / 6, (30 - 22) / 6, loc=22, scale=6)
    assert x.min() >= 15 and x.max() <= 30
    assert stats.kstest(x, law.cdf).pvalue > 1e-3
    assert dist.marginal().mean() == pytest.approx(law.mean(), rel=1e-12)
    uniform = shared.Uniform(distribution="uniform", low=-12.0, high=-8.0)
    rng, twin = np.random.default_rng(4), np.random.default_rng(4)
    assert [uniform.draw(rng) for _ in range(50)] == twin.uniform(-12.0, -8.0, 50).tolist()
    with pytest.raises(ValueError, match="probability lies in"):
        shared.Mixture(
            distribution="mixture", weights=[1], means=[0.0], stds=[1.0], low=10.0, high=11.0
        )
