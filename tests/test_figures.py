"""Figures rendered and checked for what can be checked: no legend over the plotted data,
axis labels in words with units, no empty axes, wheels named as people number them, one
panel per axle, categorical sweeps per category, mode shapes against their closed form."""

from __future__ import annotations

import re

import numpy as np
import pytest
from crossing import make_case

pytest.importorskip("matplotlib")

from vbi.cli import main
from vbi.io.hdf5 import write_results
from vbi.plots.crossing import FIGURES, dof_words, draw, unavailable
from vbi.simulate import simulate

SHORT = {
    "spans": [10.0],
    "supports": ["pinned", "pinned"],
    "elements_per_span": 6,
    "section": {"E": 3.5e10, "I": 0.4, "mass_per_length": 12000.0},
    "damping": {"ratio": 0.03},
}
UNIT = re.compile(r"\((mm|m|s|kN|kN m|m/s|m/s²|rad/s²|scaled)\)")


@pytest.fixture(scope="module")
def truck3d():
    """The 3D 5-axle truck (10 wheels) on two different tracks."""
    road = {
        "components": [
            {"profile": "iso8608", "class": "B"},
            {"profile": "step", "at": 5.0, "height": 0.01, "track": "right"},
        ],
        "coherence": {"separation": 1.8},
        "seed": 3,
    }
    case = make_case(
        bridge=SHORT,
        vehicles=[{"model": "5-axle-articulated-3d", "speed": 20.0, "start": -1.0}],
        road=road,
        solver={"dt": 0.004},
        output={"sensors": [{"name": "midspan", "x": 5.0}, {"name": "quarter", "x": 2.5}]},
        name="truck-3d",
    )
    return simulate(case)


def _display_points(artist) -> np.ndarray:
    """The plotted data of a line or a filled area in display coordinates."""
    if hasattr(artist, "get_xydata"):
        xy = np.asarray(artist.get_xydata(), float)
    else:
        paths = artist.get_paths()
        xy = np.vstack([p.vertices for p in paths]) if paths else np.empty((0, 2))
    xy = xy[np.all(np.isfinite(xy), axis=1)]
    return artist.get_transform().transform(xy) if xy.size else xy


def check_figure(fig) -> None:
    """No legend over the data of any axes, every axes labelled with words and a unit, no
    axes without data."""
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    legends = [ax.get_legend() for ax in fig.axes if ax.get_legend() is not None]
    legends += list(fig.legends)
    assert legends, "a figure without a legend"
    for ax in fig.axes:
        artists = [a for a in ax.lines if len(a.get_xdata()) > 1]
        artists += [c for c in ax.collections if c.get_paths()]
        assert artists, f"empty axes {ax.get_title()!r}"
        ylabel = ax.get_ylabel()
        assert UNIT.search(ylabel) or ylabel.startswith("DAF of the"), ylabel  # DAF: ratio
        assert "[" not in ax.get_ylabel() + ax.get_xlabel(), "units in words: (m), not [m]"
        for legend in legends:
            box = legend.get_window_extent(renderer)
            for artist in artists:
                xy = _display_points(artist)
                inside = (
                    (xy[:, 0] > box.x0)
                    & (xy[:, 0] < box.x1)
                    & (xy[:, 1] > box.y0)
                    & (xy[:, 1] < box.y1)
                )
                assert not inside.any(), f"legend over {artist.get_label()!r} in {ax}"
    bottom = [ax for ax in fig.axes if ax.get_subplotspec().is_last_row()]
    assert all(ax.get_xlabel() for ax in bottom)


@pytest.mark.parametrize("name", list(FIGURES))
def test_crossing_figures_are_publishable(truck3d, name):
    assert unavailable(truck3d, name) is None
    check_figure(draw(truck3d, name))


def test_ten_wheels_one_panel_per_axle_named_from_one(truck3d):
    fig = draw(truck3d, "contact")
    titles = [ax.get_title() for ax in fig.axes]
    assert titles == [f"vehicle 1, axle {k}" for k in range(1, 6)]
    for ax, k in zip(fig.axes, range(5), strict=True):
        right = [i for i, w in enumerate(truck3d.wheels) if w.axle == k and w.side == "right"]
        np.testing.assert_allclose(
            ax.lines[2].get_ydata(), 1e-3 * truck3d.contact_force[:, right[0]]
        )
    labels = [t.get_text() for t in fig.legends[0].get_texts()]
    assert labels == ["left", "right", "static load", "wheels on the bridge"]
    assert [w.label for w in truck3d.wheels[:2]] == ["v1-a1-left", "v1-a1-right"]
    assert truck3d.wheels[3].name == "vehicle 1, axle 2, right"


def test_vehicle_figure_has_axle_accelerations(truck3d):
    fig = draw(truck3d, "vehicle")
    assert len(fig.axes) == 3 and "axle (unsprung)" in fig.axes[2].get_ylabel()
    names = [t.get_text() for t in fig.axes[2].get_legend().get_texts()]
    assert names[:2] == ["axle 1 left", "axle 1 right"]
    assert dof_words("theta_S") == "trailer pitch" and dof_words("y_T") == "tractor bounce"
    j = truck3d.vehicle_dof_names[0].index("y_1L")
    np.testing.assert_allclose(fig.axes[2].lines[0].get_ydata(), truck3d.vehicle_dofs[0][:, 2, j])


def _study(tmp_path, sweep: str) -> str:
    base = tmp_path / "base.yaml"
    base.write_text(
        "name: small\n"
        "bridge: {spans: [8.0], supports: [pinned, pinned], elements_per_span: 4,\n"
        "         section: {E: 3.5e10, I: 0.3, mass_per_length: 12000.0}}\n"
        "vehicles: [{model: quarter-car, speed: 15.0, start: -1.0}]\n"
        "road: {profile: iso8608, class: B}\n"
        "solver: {dt: 0.005}\n"
        "output: {sensors: [{name: midspan, x: 4.0}]}\n"
    )
    study = tmp_path / "study.yaml"
    study.write_text(f"name: s\nbase: base.yaml\nsweep:\n{sweep}repeats: 2\nseed: 1\n")
    out = tmp_path / "study.h5"
    assert main(["batch", str(study), "-o", str(out), "-j", "1", "--no-progress"]) == 0
    return str(out)


def test_categorical_sweep_plots_daf_per_category(tmp_path):
    from vbi.plots.study import figures

    path = _study(tmp_path, "  vehicles[0].model: [quarter-car, 2-axle-rigid]\n")
    fig = figures(path, ["daf"])["daf"]
    check_figure(fig)
    ax = fig.axes[-1]
    assert [t.get_text() for t in ax.get_xticklabels()] == ["quarter-car", "2-axle-rigid"]
    assert ax.get_xlabel() == "vehicle 1 model"
    assert "DAF per vehicle 1 model" in fig._suptitle.get_text()


def test_many_curves_keep_readable_ranges(tmp_path):
    from vbi.plots.study import MAX_BANDS, figures

    sweep = "  road.class: [A, B, C, D]\n  vehicles[0].speed: [10.0, 20.0]\n"
    fig = figures(_study(tmp_path, sweep), ["daf"])["daf"]
    check_figure(fig)
    ax = fig.axes[0]
    assert fig.axes[-1].get_xlabel() == "vehicle 1 speed (m/s)"
    medians = [ln for ln in ax.lines if ln.get_marker() == "o" and len(ln.get_xdata()) == 2]
    assert len(medians) == 4 > MAX_BANDS
    # with more lines than bands, the ranges are bars dodged apart: no two medians share an x
    xs = np.concatenate([ln.get_xdata() for ln in medians])
    assert len(np.unique(np.round(xs, 9))) == xs.size


def test_modes_plot_and_csv_give_the_closed_form_shapes(tmp_path, capsys):
    csv, png = tmp_path / "modes.csv", tmp_path / "modes.png"
    assert main(["modes", "ss-25m", "-n", "4", "--csv", str(csv), "--plot", str(png)]) == 0
    header = csv.read_text().splitlines()[0]
    assert header.startswith("x [m], y [m], mode 1 (4.09") and "mode 4" in header
    data = np.loadtxt(csv, delimiter=",", skiprows=1)
    x = data[:, 0]
    for k in range(1, 5):  # a simply supported beam: sin(k pi x / L), scaled to a peak of 1
        shape = np.sin(k * np.pi * x / 25.0)
        shape *= np.sign(shape[np.argmax(np.abs(shape))])
        np.testing.assert_allclose(data[:, 1 + k], shape, atol=2e-4)
    assert png.stat().st_size > 10_000


def test_profile_figure_notes_class_rms_and_iri(tmp_path, capsys):
    from pathlib import Path

    root = Path(__file__).resolve().parent.parent
    fig = tmp_path / "p.png"
    args = ["profile", str(root / "cases" / "roads" / "iso-class-b.yaml"), "--length", "30"]
    from vbi.commands import profile

    seen = {}
    real = profile._plot

    def spy(path, x, z, title, tracks):
        seen["title"], seen["tracks"] = title, tracks
        real(path, x, z, title, tracks)

    profile._plot = spy
    try:
        assert main([*args, "--plot", str(fig)]) == 0
    finally:
        profile._plot = real
    assert fig.stat().st_size > 10_000
    assert seen["title"].endswith("road profile, ISO 8608 class B")
    assert seen["tracks"][0]["iri_m_per_km"] > 0


def test_smooth_road_and_moving_force_have_no_empty_figure(tmp_path):
    force = {"kind": "moving-force", "axles": [{"x": 0.0, "load": 1.0e5}]}
    case = make_case(
        bridge=SHORT,
        vehicles=[{"model": force, "speed": 20.0, "start": -1.0}],
        solver={"dt": 0.005},
        output={"sensors": [{"name": "midspan", "x": 5.0}]},
    )
    results = simulate(case)
    assert unavailable(results, "road") and unavailable(results, "vehicle")
    path = write_results(results, tmp_path / "f.h5")
    assert main(["plot", str(path)]) == 0
    assert sorted(p.name for p in tmp_path.glob("*.png")) == [
        "f-contact.png", "f-deflection.png", "f-envelope.png", "f-moment.png"
    ]  # fmt: skip
