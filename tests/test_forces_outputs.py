"""Envelopes, undefined DAFs, reactions and strains at sensors, influence lines, and the
results file (format 2, format-1 files still read)."""

from __future__ import annotations

import copy
import json

import h5py
import numpy as np
import pytest
from crossing import SS25, make_case

import vbi
from vbi.cli import main
from vbi.errors import InputError
from vbi.io.hdf5 import load_results, write_results
from vbi.reduce import Reducer, reduce_results
from vbi.results import DAF_MIN_STATIC_FRACTION

EI = SS25["section"]["E"] * SS25["section"]["I"]
BRIDGE = {**SS25, "elements_per_span": 20, "damping": {"ratio": 0.03, "modes": [1, 2]}}
TRUCK = [{"model": "2-axle-rigid", "speed": 22.2, "start": -10.0}]
SENSORS = [
    {"name": "left-end", "x": 0.0},
    {"name": "quarter", "x": 6.25, "fibre_z": -0.9},
    {"name": "midspan", "x": 12.5, "fibre_z": -0.9},
    {"name": "right-end", "x": 25.0},
]


@pytest.fixture(scope="module")
def run():
    case = make_case(bridge=BRIDGE, vehicles=TRUCK, output={"sensors": SENSORS})
    return vbi.simulate(case)


def test_the_envelope_at_a_sensor_node_is_the_extreme_of_its_histories(run):
    env = run.envelope
    assert set(env.quantities) == {"deflection", "moment", "shear"}
    for s in run.sensors:
        i = int(np.argmin(np.abs(env.x - s.x)))
        for key in env.quantities:
            e, dyn, st = env[key], s.histories[key], s.histories[f"{key}_static"]
            scale = max(np.max(np.abs(dyn)), 1.0)
            assert e.dynamic_max[i] == pytest.approx(dyn.max(), abs=1e-12 * scale)
            assert e.dynamic_min[i] == pytest.approx(dyn.min(), abs=1e-12 * scale)
            assert e.static_max[i] == pytest.approx(st.max(), abs=1e-12 * scale)
            assert e.static_min[i] == pytest.approx(st.min(), abs=1e-12 * scale)


def test_envelope_daf_along_the_span_matches_the_sensor_daf(run):
    daf = run.envelope["moment"].daf()
    i = int(np.argmin(np.abs(run.envelope.x - 12.5)))
    assert daf[i] == pytest.approx(run.summary()["sensors"]["midspan"]["moment"]["daf"], rel=1e-12)
    assert np.isnan(daf[0]) and np.isnan(daf[-1])  # pinned ends: undefined


def test_a_daf_at_a_pinned_end_is_undefined_with_its_reason(run):
    s = run.summary()["sensors"]["left-end"]
    assert s["moment"]["daf"] is None
    assert "static" in s["moment"]["daf_undefined"]
    assert s["deflection"]["daf"] is None  # w = 0 at a support
    # the threshold is a documented fraction of the bridge's largest static moment
    ref = run.envelope["moment"].reference
    assert ref == pytest.approx(
        abs(run.summary()["sensors"]["midspan"]["moment"]["static_extreme_nm"]), rel=0.05
    )
    assert DAF_MIN_STATIC_FRACTION == 0.01


def test_the_json_summary_prints_null_and_the_table_a_dash(tmp_path, capsys):
    case = tmp_path / "c.yaml"
    case.write_text(
        "name: t\nbridge: ss-25m\nvehicles: [{model: 2-axle-rigid, speed: 20, start: -10}]\n"
        "output: {sensors: [{name: end, x: 0.0}, {name: mid, x: 12.5}]}\n"
    )
    assert main(["run", str(case), "--no-output", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["sensors"]["end"]["moment"]["daf"] is None
    assert out["sensors"]["mid"]["moment"]["daf"] > 1.0
    assert main(["run", str(case), "--no-output"]) == 0
    text = capsys.readouterr().out
    assert "end: moment DAF undefined (-)" in text


def test_reactions_at_supports_equal_statics_and_strain_is_minus_z_m_over_ei(run):
    L = 25.0
    loads = np.array([w.static_load for w in run.wheels])
    on = run.wheel_on_bridge
    x = run.wheel_x
    left = (np.where(on, (L - x) / L, 0.0) * loads).sum(axis=1)
    right = (np.where(on, x / L, 0.0) * loads).sum(axis=1)
    np.testing.assert_allclose(run.sensor("left-end").reaction_static, left, atol=1e-9 * left.max())
    np.testing.assert_allclose(
        run.sensor("right-end").reaction_static, right, atol=1e-9 * left.max()
    )
    assert np.isnan(run.sensor("midspan").reaction).all()  # not a support
    mid = run.sensor("midspan")
    for a, b in ((mid.strain, mid.moment), (mid.strain_static, mid.moment_static)):
        np.testing.assert_allclose(a, 0.9 * b / EI, rtol=0, atol=1e-12 * np.max(np.abs(a)))
    s = run.summary()["sensors"]
    assert s["midspan"]["strain"]["daf"] == pytest.approx(s["midspan"]["moment"]["daf"], rel=1e-12)
    assert s["left-end"]["reaction"]["daf"] > 0.9
    assert "reaction" not in s["midspan"] and "strain" not in s["left-end"]


def test_the_sum_of_the_reactions_is_the_load_on_the_bridge_plus_the_inertia(run):
    # global vertical equilibrium of the deck at every step: R_left + R_right = Σ λ_on +
    # ∫ m (ü + α u̇) dx (the βK part of the damping is internal and sums to zero)
    case = make_case(bridge=BRIDGE, vehicles=TRUCK, output={"sensors": SENSORS})
    from vbi.coupling import march
    from vbi.prepare import prepare

    prep = prepare(case)
    m = march(prep.system, "lagrange")
    r = reduce_results(prep, m)
    b = prep.bridge
    nb = b.ndof
    # ∫ m f dx of a Hermite field: 1ᵀ M_e = m h (1/2, h/12, 1/2, -h/12) per element
    h, mu = b.element_length, b.element_mass_per_length
    weights = mu[:, None] * h[:, None] * np.stack([0.5 + 0 * h, h / 12, 0.5 + 0 * h, -h / 12], 1)
    dofs = b._element_dofs
    rigid = np.zeros(nb)
    np.add.at(rigid, dofs[dofs >= 0], weights[dofs >= 0])
    alpha = b.rayleigh[0]
    inertia = m.state[:, 2, :nb] @ rigid + alpha * (m.state[:, 1, :nb] @ rigid)
    lam = np.where(prep.contact.on_bridge, m.contact_force, 0.0).sum(axis=1)
    total = r.sensor("left-end").reaction + r.sensor("right-end").reaction
    np.testing.assert_allclose(total, lam + inertia, rtol=0, atol=1e-9 * lam.max())


def test_a_study_reducer_keeps_static_envelopes_only(run):
    case = make_case(bridge=BRIDGE, vehicles=TRUCK, output={"sensors": SENSORS})
    from vbi.coupling import march
    from vbi.prepare import prepare
    from vbi.reduce import MarchRecord

    prep = prepare(case)
    m = march(prep.system, "lagrange")
    reducer = Reducer([prep], histories=False)
    reducer.feed(m)
    r = reducer.results(0, MarchRecord.of(m), 0.0)
    assert r.envelope["moment"].dynamic_max is None
    np.testing.assert_array_equal(
        r.envelope["moment"].static_max, run.envelope["moment"].static_max
    )
    assert r.summary()["sensors"]["left-end"]["moment"]["daf"] is None


def test_the_results_file_keeps_envelopes_and_format_1_files_still_read(run, tmp_path):
    path = write_results(run, tmp_path / "r.h5")
    back = load_results(path)
    for key, e in run.envelope.quantities.items():
        np.testing.assert_array_equal(back.envelope[key].dynamic_max, e.dynamic_max)
        np.testing.assert_array_equal(back.envelope[key].static_min, e.static_min)
    with h5py.File(path, "a") as f:
        assert f.attrs["format_version"] == 2
        assert f["envelope"].attrs["daf_min_static_fraction"] == DAF_MIN_STATIC_FRACTION
        # what a format-1 file lacks
        f.attrs["format_version"] = 1
        del f["envelope"]
        for key in ("shear_static", "reaction", "reaction_static", "strain", "strain_static"):
            del f["sensors"][key]
    old = load_results(path)
    assert old.envelope is None
    s = old.summary()["sensors"]["midspan"]
    assert "shear" not in s and s["moment"]["daf"] == pytest.approx(
        run.summary()["sensors"]["midspan"]["moment"]["daf"]
    )
    assert main(["export", str(path), "--csv", str(tmp_path / "csv")]) == 0
    assert not (tmp_path / "csv" / "envelope.csv").exists()


def test_envelope_csv_and_figure(run, tmp_path):
    pytest.importorskip("matplotlib")
    path = write_results(run, tmp_path / "r.h5")
    assert main(["export", str(path), "--csv", str(tmp_path / "csv")]) == 0
    lines = (tmp_path / "csv" / "envelope.csv").read_text().splitlines()
    assert lines[0].startswith("x [m],deflection dynamic max [m]")
    assert "moment daf [1]" in lines[0] and "shear static min [N]" in lines[0]
    assert len(lines) == 1 + run.envelope.x.size
    assert main(["plot", str(path), "--what", "envelope", "-o", str(tmp_path / "e.png")]) == 0
    assert (tmp_path / "e.png").stat().st_size > 10_000


@pytest.mark.parametrize("at", [6.0, 12.5, 17.3])
def test_vbi_influence_is_the_closed_form(at, tmp_path, capsys):
    L = 25.0
    out = tmp_path / "il.csv"
    assert (
        main(["influence", "ss-25m", "-q", "moment", "--at", str(at), "--csv", str(out), "--json"])
        == 0
    )
    line = json.loads(capsys.readouterr().out)
    x, v = np.array(line["x_m"]), np.array(line["values"])
    want = np.where(x <= at, x * (L - at) / L, at * (L - x) / L)
    np.testing.assert_allclose(v, want, rtol=0, atol=1e-9 * want.max())
    assert line["units"] == "N m/N"
    rows = out.read_text().splitlines()
    assert rows[0] == "x_m,moment_N_m/N" and len(rows) == 1 + x.size
    assert main(["influence", "ss-25m", "-q", "shear", "--at", str(at), "--json"]) == 0
    line = json.loads(capsys.readouterr().out)
    x, v = np.array(line["x_m"]), np.array(line["values"])
    want = np.where(x <= at, -x / L, (L - x) / L)  # V(at+) for a unit downward force
    np.testing.assert_allclose(v, want, rtol=0, atol=1e-9)


def test_vbi_influence_reaction_and_deflection_and_errors(tmp_path, capsys):
    assert main(["influence", "continuous-2x25m", "-q", "reaction", "--at", "25", "--json"]) == 0
    line = json.loads(capsys.readouterr().out)
    x, v = np.array(line["x_m"]), np.array(line["values"])
    # three-moment equation: middle reaction of two equal spans for a unit load at a in span 1
    L = 25.0
    a = np.where(x <= L, x, 2 * L - x)
    want = a / L + a * (L**2 - a**2) / (2 * L**3)
    np.testing.assert_allclose(v, want, rtol=0, atol=1e-9)
    assert main(["influence", "ss-25m", "-q", "deflection", "--at", "12.5", "--json"]) == 0
    line = json.loads(capsys.readouterr().out)
    assert line["min"]["value"] == pytest.approx(-(25.0**3) / (48 * EI), rel=1e-9)
    assert main(["influence", "ss-25m", "-q", "reaction", "--at", "12"]) == 1
    assert "not a support" in capsys.readouterr().err
    assert main(["influence", "ss-25m", "--at", "30"]) == 1
    assert "on the bridge" in capsys.readouterr().err


def test_vbi_influence_plot(tmp_path):
    pytest.importorskip("matplotlib")
    png = tmp_path / "il.png"
    assert main(["influence", "ss-25m", "--at", "10", "--plot", str(png)]) == 0
    assert png.stat().st_size > 5_000


def test_a_strain_sensor_spec_needs_a_finite_fibre(tmp_path):
    bad = copy.deepcopy(SENSORS)
    bad[1]["fibre_z"] = "low"
    with pytest.raises(InputError, match="fibre_z"):
        make_case(bridge=BRIDGE, vehicles=TRUCK, output={"sensors": bad})


def test_chunked_reduction_equals_the_whole_march(run):
    # the sink of a lockstep march takes chunks; a solo march is fed at once (in blocks)
    from vbi.coupling import march
    from vbi.prepare import prepare
    from vbi.reduce import MarchRecord

    prep = prepare(make_case(bridge=BRIDGE, vehicles=TRUCK, output={"sensors": SENSORS}))
    m = march(prep.system, "lagrange")
    whole = reduce_results(prep, m)
    reducer = Reducer([prep], histories=True)
    for lo in range(0, len(m.t), 97):
        reducer(lo, m.state[lo : lo + 97, None], m.contact_force[lo : lo + 97, None])
    chunked = reducer.results(0, MarchRecord.of(m), 0.0)
    for a, b in zip(whole.sensors, chunked.sensors, strict=True):
        for key in a.histories:
            np.testing.assert_allclose(a.histories[key], b.histories[key], rtol=1e-13, atol=1e-300)
    for key, e in whole.envelope.quantities.items():
        np.testing.assert_allclose(e.dynamic_max, chunked.envelope[key].dynamic_max, rtol=1e-13)
        np.testing.assert_allclose(e.dynamic_min, chunked.envelope[key].dynamic_min, rtol=1e-13)
