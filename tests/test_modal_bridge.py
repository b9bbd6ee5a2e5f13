"""Modal bridges (issue #13): reductions of vbi's bridges and imported mode files.

Independent references: the full finite-element crossing (all modes kept is a change of
basis), the sprung mass on the Yang–Yau bridge by the exact sine modes integrated with DOP853
(``sprung_mass_modal``), and the modes of a simply supported rectangular Kirchhoff plate
(closed form) sampled on a quad mesh, under a moving force integrated independently.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from crossing import SS25, YANG_YAU, make_case, moving_force
from scipy.integrate import solve_ivp
from test_crossing_closed_form import sprung_mass_modal

import vbi
from vbi.bridge.modal import ModalBridge
from vbi.bridge.modefile import write_mode_file
from vbi.bridge.protocol import Bridge
from vbi.bridge.registry import build_bridge
from vbi.cli import main
from vbi.errors import InputError
from vbi.simulate import simulate

ROOT = Path(__file__).resolve().parent.parent
TRUCK = [{"model": "5-axle-articulated", "speed": 25.0, "start": -13.0}]
SENSORS = {"sensors": [{"name": "mid", "x": 12.5}, {"name": "quarter", "x": 6.25}]}


def crossing(bridge, vehicles=TRUCK, dt=1e-3, **kw):
    return simulate(make_case(bridge=bridge, vehicles=vehicles, solver={"dt": dt}, **kw))


def daf(res, sensor, quantity="deflection"):
    return res.summary()["sensors"][sensor][quantity]["daf"]


@pytest.fixture(scope="module")
def full():
    return crossing("ss-25m", output=SENSORS)


def test_a_modal_bridge_conforms_to_the_protocol_and_solves_diagonally():
    bridge = build_bridge(
        make_case(bridge={"kind": "modal", "of": "ss-25m", "modes": 6}, vehicles=TRUCK).bridge
    )
    assert isinstance(bridge, Bridge) and isinstance(bridge, ModalBridge)
    assert bridge.ndof == 6 and bridge.dof_names[0] == "q1"
    solver = bridge.effective_solver(bridge.K + 3.0 * bridge.M + 0.1 * bridge.C)
    assert solver.name == "diagonal" and solver.predicts_by_inverse
    assert solver.factorizations == 0
    np.testing.assert_allclose(
        solver.inverse @ (bridge.K + 3.0 * bridge.M).toarray()
        + 0.1 * solver.inverse @ bridge.C.toarray(),
        np.eye(6),
        atol=1e-14,
    )
    # Rayleigh damping projected: ζ_i = α/2ω_i + βω_i/2 with the beam's (α, β)
    beam = build_bridge(make_case(bridge="ss-25m", vehicles=TRUCK).bridge)
    alpha, beta = beam.rayleigh
    omega = 2 * np.pi * bridge.frequencies_hz
    np.testing.assert_allclose(
        bridge.damping_ratios, alpha / (2 * omega) + beta * omega / 2, rtol=1e-10
    )
    assert bridge.damping_ratios[:2] == pytest.approx([0.03, 0.03], rel=1e-10)


def test_all_modes_kept_reproduce_the_full_model(full):
    modal = crossing({"kind": "modal", "of": "ss-25m", "modes": 80}, output=SENSORS)
    assert modal.info["march_bridge_solver"] == "diagonal"
    for name in ("mid", "quarter"):
        a, b = full.sensor(name), modal.sensor(name)
        for q, tol in (
            ("deflection", 1e-9),
            ("moment", 1e-9),
            ("deflection_static", 1e-9),
            ("acceleration", 1e-8),
        ):
            x, y = getattr(a, q), getattr(b, q)
            assert np.abs(x - y).max() <= tol * np.abs(x).max(), (name, q)
        assert daf(modal, name) == pytest.approx(daf(full, name), rel=1e-9)
        assert daf(modal, name, "moment") == pytest.approx(daf(full, name, "moment"), rel=1e-9)
    scale = np.abs(full.contact_force).max()
    assert np.abs(modal.contact_force - full.contact_force).max() <= 1e-9 * scale


def test_truncation_deflection_fast_moment_slow(full):
    """Ten modes: deflection DAF within 0.1 %. The error of the history falls like n⁻³ for
    deflection and like n⁻¹ for moment (modal series of a point load: Σ j⁻⁴ vs Σ j⁻²)."""
    ns = np.array([5, 10, 20, 40])
    err_w, err_m, daf_m = [], [], []
    a = full.sensor("mid")
    for n in ns:
        r = crossing({"kind": "modal", "of": "ss-25m", "modes": int(n)}, output=SENSORS)
        b = r.sensor("mid")
        err_w.append(np.abs(b.deflection - a.deflection).max() / np.abs(a.deflection).max())
        err_m.append(np.abs(b.moment - a.moment).max() / np.abs(a.moment).max())
        daf_m.append(abs(daf(r, "mid", "moment") / daf(full, "mid", "moment") - 1))
        if n == 10:
            assert daf(r, "mid") == pytest.approx(daf(full, "mid"), rel=1e-3)
            assert daf(r, "quarter") == pytest.approx(daf(full, "quarter"), rel=1e-3)
    rate_w = np.polyfit(np.log(ns), np.log(err_w), 1)[0]
    rate_m = np.polyfit(np.log(ns), np.log(err_m), 1)[0]
    assert -3.6 < rate_w < -2.4, (rate_w, err_w)
    assert -1.5 < rate_m < -0.7, (rate_m, err_m)
    assert all(m > 10 * w for w, m in zip(err_w, err_m, strict=True))
    # docs/modal.md: moment DAF errors 0.76 % (5 modes), 0.48 % (10), 0.47 % (20), 0.16 % (40)
    assert daf_m[3] < 3e-3 and daf_m[3] < 0.5 * daf_m[0] and max(daf_m) < 1e-2, daf_m


def test_sprung_mass_on_a_modal_yang_yau_bridge_matches_the_exact_sine_modes():
    v, m, k = 100 / 3.6, 5750.0, 1.595e6
    EI, mu, L = 2.87e9 * 2.9, 2303.0, 25.0
    res = crossing(
        {"kind": "modal", "of": YANG_YAU, "modes": 10},
        vehicles=[{"model": "yang-yau-sprung-mass", "speed": v, "start": 0.0}],
        dt=1e-4,
    )
    at, T = sprung_mass_modal(v, m, k, EI, mu, L)
    mid, force = at(np.linspace(0, T, 4001))
    exact_daf = -mid.min() / (m * 9.81 * L**3 / (48 * EI))
    assert daf(res, "midspan") == pytest.approx(exact_daf, rel=2e-3)
    on = res.wheel_on_bridge[:, 0]
    assert res.contact_force[on, 0].max() == pytest.approx(force.max(), rel=2e-3)
    assert res.contact_force[on, 0].min() == pytest.approx(force.min(), rel=2e-3)


# --------------------------------------------------------------------------- mode files


def sine_mode_file(
    tmp_path,
    n_nodes=201,
    n_modes=10,
    slopes=True,
    suffix=".vtu",
    L=25.0,
    EI=2.87e9 * 2.9,
    mu=2303.0,
):
    """The exact sine modes of a simply supported beam sampled on a line mesh, and the
    bridge YAML beside them."""
    x = np.linspace(0.0, L, n_nodes)
    j = np.arange(1, n_modes + 1)
    a = np.sqrt(2 / (mu * L))
    kx = np.outer(x, j * np.pi / L)
    fields = {"moment": -EI * a * (j * np.pi / L) ** 2 * np.sin(kx)}
    if slopes:
        fields["rotation"] = a * (j * np.pi / L) * np.cos(kx)
    points = np.column_stack([x, np.zeros_like(x), np.zeros_like(x)])
    cells = [("line", np.column_stack([np.arange(n_nodes - 1), np.arange(1, n_nodes)]))]
    path = tmp_path / f"sine{suffix}"
    write_mode_file(path, points, cells, a * np.sin(kx), fields)
    f = (j * np.pi / L) ** 2 * np.sqrt(EI / mu) / (2 * np.pi)
    yaml = tmp_path / "sine.yaml"
    yaml.write_text(f"kind: modal\nfile: {path.name}\nfrequencies_hz: {f.tolist()}\n")
    return yaml


@pytest.mark.parametrize(("slopes", "suffix"), [(True, ".vtu"), (False, ".xdmf")])
def test_a_mode_file_of_exact_sine_modes_gives_the_independent_sprung_mass(
    tmp_path, slopes, suffix
):
    v, m, k = 100 / 3.6, 5750.0, 1.595e6
    EI, mu, L = 2.87e9 * 2.9, 2303.0, 25.0
    yaml = sine_mode_file(tmp_path, slopes=slopes, suffix=suffix)
    res = crossing(
        str(yaml),
        vehicles=[{"model": "yang-yau-sprung-mass", "speed": v, "start": 0.0}],
        dt=1e-4,
        output={"sensors": [{"name": "midspan", "x": 12.5}]},
    )
    at, T = sprung_mass_modal(v, m, k, EI, mu, L)
    mid, force = at(np.linspace(0, T, 4001))
    exact_daf = -mid.min() / (m * 9.81 * L**3 / (48 * EI))
    assert daf(res, "midspan") == pytest.approx(exact_daf, rel=2e-3)
    on = res.wheel_on_bridge[:, 0]
    assert res.contact_force[on, 0].max() == pytest.approx(force.max(), rel=2e-3)
    assert set(res.summary()["sensors"]["midspan"]) >= {"deflection", "moment"}


def plate_mode_file(tmp_path, a=20.0, b=8.0, nx=80, ny=32, rho_h=1200.0, D=4.0e8):
    """Exact modes of a simply supported rectangular Kirchhoff plate, y in [−b/2, b/2],
    sampled on a quad mesh (mass-normalised: φ = 2/√(ρh a b) sin(mπx/a) sin(nπ(y+b/2)/b))."""
    pairs = sorted(
        ((m, n) for m in range(1, 7) for n in range(1, 4)),
        key=lambda p: (p[0] / a) ** 2 + (p[1] / b) ** 2,
    )[:12]
    omega = np.array(
        [np.pi**2 * ((m / a) ** 2 + (n / b) ** 2) * np.sqrt(D / rho_h) for m, n in pairs]
    )
    x, y = np.meshgrid(np.linspace(0, a, nx + 1), np.linspace(-b / 2, b / 2, ny + 1), indexing="ij")
    points = np.column_stack([x.ravel(), y.ravel(), np.zeros(x.size)])
    idx = np.arange(x.size).reshape(x.shape)
    quads = np.column_stack(
        [idx[:-1, :-1].ravel(), idx[1:, :-1].ravel(), idx[1:, 1:].ravel(), idx[:-1, 1:].ravel()]
    )

    def phi(xp, yp):
        return np.column_stack(
            [
                2
                / np.sqrt(rho_h * a * b)
                * np.sin(m * np.pi * xp / a)
                * np.sin(n * np.pi * (yp + b / 2) / b)
                for m, n in pairs
            ]
        )

    path = tmp_path / "plate.xdmf"
    write_mode_file(path, points, [("quad", quads)], phi(points[:, 0], points[:, 1]))
    f = omega / (2 * np.pi)
    return path, f, omega, phi


def test_plate_modes_on_a_quad_mesh_give_the_closed_form_moving_force(tmp_path):
    a, P, v, lane = 20.0, 1.0e5, 15.0, 1.0
    path, f, omega, phi = plate_mode_file(tmp_path)
    bridge = {"kind": "modal", "file": str(path), "frequencies_hz": f.tolist(), "lane": lane}
    res = crossing(
        bridge,
        vehicles=[{"model": moving_force(P), "speed": v, "start": 0.0}],
        dt=1e-4,
        output={"sensors": [{"name": "centre", "x": a / 2}]},
    )

    def rhs(t, y):  # q̈ + ω² q = −P φ(vt, lane) (force down), undamped
        n = omega.size
        load = -P * phi(np.array([v * t]), np.array([lane]))[0] if v * t <= a else 0.0
        return np.concatenate([y[n:], -(omega**2) * y[:n] + load])

    T = a / v
    sol = solve_ivp(
        rhs,
        (0, T),
        np.zeros(2 * omega.size),
        method="DOP853",
        rtol=1e-10,
        atol=1e-14,
        dense_output=True,
    )
    on = res.t <= T
    exact = phi(np.array([a / 2]), np.array([0.0]))[0] @ sol.sol(res.t[on])[: omega.size]
    got = res.sensor("centre").deflection[on]
    assert np.abs(got - exact).max() < 2e-3 * np.abs(exact).max()
    assert got.min() == pytest.approx(exact.min(), rel=2e-3)
    # no moment fields in the file: no moments at sensors, and no guessing
    assert "moment" not in res.summary()["sensors"]["centre"]


def test_export_and_read_back_reproduce_the_modal_run(tmp_path):
    out = tmp_path / "ss.xdmf"
    assert main(["modes", "ss-25m", "-n", "30", "--export", str(out)]) == 0
    assert out.exists() and out.with_suffix(".h5").exists()
    reduced = crossing({"kind": "modal", "of": "ss-25m", "modes": 30}, output=SENSORS)
    back = crossing(str(out.with_suffix(".yaml")), output=SENSORS)
    for name in ("mid", "quarter"):
        for q in ("deflection", "acceleration"):
            x, y = getattr(reduced.sensor(name), q), getattr(back.sensor(name), q)
            assert np.abs(x - y).max() <= 1e-10 * np.abs(x).max(), (name, q)
        # a mode file carries per-mode moment fields (mode-displacement superposition); the
        # reduced model recovers moments through its parent's end-force recovery, which also
        # has the inertia and wheel-load terms: with 30 of 80 modes they differ by < 1 %
        x, y = reduced.sensor(name).moment, back.sensor(name).moment
        assert np.abs(x - y).max() <= 1e-2 * np.abs(x).max(), name
    scale = np.abs(reduced.contact_force).max()
    assert np.abs(back.contact_force - reduced.contact_force).max() <= 1e-10 * scale
    # and a file bridge exported again is the same bridge
    again = tmp_path / "again.vtu"
    assert main(["modes", str(out.with_suffix(".yaml")), "-n", "30", "--export", str(again)]) == 0
    third = crossing(str(again.with_suffix(".yaml")), output=SENSORS)
    np.testing.assert_allclose(
        third.sensor("mid").deflection,
        back.sensor("mid").deflection,
        rtol=0,
        atol=1e-12 * np.abs(back.sensor("mid").deflection).max(),
    )


def test_max_frequency_keeps_the_modes_below_it():
    case = make_case(bridge={"kind": "modal", "of": SS25, "max_frequency": 60.0}, vehicles=TRUCK)
    bridge = build_bridge(case.bridge)
    assert bridge.ndof == 3 and bridge.frequencies_hz[-1] < 60.0
    assert bridge.damping_ratios == pytest.approx(np.zeros(3))  # SS25 is undamped
    case = make_case(
        bridge={
            "kind": "modal",
            "of": SS25,
            "modes": 4,
            "damping": {"ratio": [0.01, 0.02, 0.03, 0.04]},
        },
        vehicles=TRUCK,
    )
    assert build_bridge(case.bridge).damping_ratios.tolist() == [0.01, 0.02, 0.03, 0.04]


# --------------------------------------------------------------------------- errors


def errors_of(tmp_path, capsys, bridge_yaml: str) -> str:
    (tmp_path / "b.yaml").write_text(bridge_yaml)
    case = tmp_path / "case.yaml"
    case.write_text(
        "name: c\nbridge: b.yaml\nvehicles: [{model: 2-axle-rigid, speed: 20.0, start: -6.0}]\n"
    )
    assert main(["validate", str(case)]) == 1
    return capsys.readouterr().err.strip()


def test_bad_mode_files_give_one_line_errors_naming_file_and_field(tmp_path, capsys):
    x = np.linspace(0, 20, 11)
    points = np.column_stack([x, 0 * x, 0 * x])
    cells = [("line", np.column_stack([np.arange(10), np.arange(1, 11)]))]
    good = np.column_stack([np.sin(np.pi * x / 20), np.sin(2 * np.pi * x / 20)])
    write_mode_file(tmp_path / "nan.vtu", points, cells, np.where(x[:, None] > 5, np.nan, good))
    err = errors_of(tmp_path, capsys, "kind: modal\nfile: nan.vtu\nfrequencies_hz: [4, 16]\n")
    assert err.count("\n") == 0 and "nan.vtu: field mode_1: non-finite values" in err
    assert "b.yaml: bridge.file:" in err or "b.yaml: file:" in err
    import meshio

    meshio.write(tmp_path / "none.vtu", meshio.Mesh(points, cells, {"w": x}))
    err = errors_of(tmp_path, capsys, "kind: modal\nfile: none.vtu\nfrequencies_hz: [4]\n")
    assert err.count("\n") == 0 and "none.vtu: no mode shapes: expected point data mode_1" in err
    write_mode_file(tmp_path / "two.vtu", points, cells, good)
    err = errors_of(tmp_path, capsys, "kind: modal\nfile: two.vtu\nfrequencies_hz: [16, 4]\n")
    assert err.count("\n") == 0 and "frequencies_hz" in err and "ascending" in err
    err = errors_of(tmp_path, capsys, "kind: modal\nfile: two.vtu\nfrequencies_hz: [4]\n")
    assert err.count("\n") == 0 and "two.vtu: holds 2 mode shapes" in err
    err = errors_of(tmp_path, capsys, "kind: modal\nfile: missing.vtu\nfrequencies_hz: [4]\n")
    assert "file: mode file not found" in err
    err = errors_of(tmp_path, capsys, "kind: modal\nfile: two.vtu\n")
    assert "needs frequencies_hz" in err


def test_a_wheel_path_that_leaves_a_plate_is_an_error_at_the_bridge(tmp_path):
    path, f, _, _ = plate_mode_file(tmp_path, nx=20, ny=8)
    bridge = {"kind": "modal", "file": str(path), "frequencies_hz": f.tolist(), "lane": 3.5}
    case = make_case(
        bridge=bridge, vehicles=[{"model": "5-axle-articulated-3d", "speed": 20.0, "start": -20.0}]
    )
    with pytest.raises(
        InputError,
        match=r"bridge: a wheel path leaves the deck: points leave "
        r"the mesh of .*plate.xdmf",
    ):
        simulate(case)
    from vbi.checks import case_from_document
    from vbi.config import Document

    data = {
        "name": "c",
        "bridge": {**bridge, "lane": 9.0},
        "vehicles": case.document.data["vehicles"],
    }
    with pytest.raises(InputError, match=r"bridge.lane: must lie on the deck, y in \[-4, 4\] m"):
        case_from_document(Document(data, "<case>"))


def test_modal_runs_march_in_lockstep_as_they_march_alone():
    from vbi.coupling import march
    from vbi.coupling.lockstep import march_lockstep
    from vbi.prepare import prepare

    preps = [
        prepare(
            make_case(
                bridge={"kind": "modal", "of": "ss-25m", "modes": 10},
                vehicles=[{"model": "5-axle-articulated", "speed": v, "start": -13.0}],
                road={"profile": "iso8608", "class": "B", "seed": seed},
                solver={"dt": 1e-3},
            )
        )
        for v, seed in ((20.0, 1), (27.0, 2), (33.0, 3))
    ]
    together = march_lockstep([p.system for p in preps])
    for prep, lock in zip(preps, together, strict=True):
        alone = march(prep.system, "lagrange")
        scale = np.abs(alone.state).max(axis=0)
        assert np.abs(lock.state - alone.state).max(axis=0).max() <= 1e-9 * scale.max()
        force = np.abs(alone.contact_force).max()
        assert np.abs(lock.contact_force - alone.contact_force).max() <= 1e-9 * force


def test_a_mode_file_in_other_axes_gives_the_same_crossing(tmp_path):
    """A plate's mesh rotated by 30° and moved: ``axis`` brings it back to bridge axes."""
    import meshio

    a, P, v = 20.0, 1.0e5, 15.0
    path, f, _, _ = plate_mode_file(tmp_path, nx=40, ny=16)
    mesh = meshio.read(path)
    angle = np.radians(30.0)
    d = np.array([np.cos(angle), np.sin(angle)])
    origin = np.array([250.0, -40.0])
    p = mesh.points
    moved = origin + np.outer(p[:, 0], d) + np.outer(p[:, 1], [-d[1], d[0]])
    write_mode_file(
        tmp_path / "moved.vtu",
        np.column_stack([moved, p[:, 2]]),
        [(c.type, c.data) for c in mesh.cells],
        np.column_stack([mesh.point_data[f"mode_{i + 1}"] for i in range(f.size)]),
    )
    runs = []
    for file, axis in (
        (path, None),
        (tmp_path / "moved.vtu", {"origin": origin.tolist(), "direction": d.tolist()}),
    ):
        bridge = {"kind": "modal", "file": str(file), "frequencies_hz": f.tolist(), "lane": 1.0}
        if axis:
            bridge["axis"] = axis
        runs.append(
            crossing(
                bridge,
                vehicles=[{"model": moving_force(P), "speed": v, "start": 0.0}],
                dt=1e-3,
                output={"sensors": [{"name": "centre", "x": a / 2}]},
            )
        )
    w0, w1 = (r.sensor("centre").deflection for r in runs)
    assert np.abs(w1 - w0).max() <= 1e-9 * np.abs(w0).max()


def test_every_coupling_method_takes_a_modal_bridge(tmp_path, capsys):
    import json

    case = tmp_path / "case.yaml"
    case.write_text(
        "name: modal-compare\nbridge: {kind: modal, of: ss-25m, modes: 10}\n"
        "vehicles: [{model: 2-axle-rigid, speed: 20.0, start: -6.0}]\n"
        "road: {profile: iso8608, class: B, seed: 3}\nsolver: {dt: 1.0e-3}\n"
    )
    assert main(["compare", str(case), "--json"]) == 0
    methods = json.loads(capsys.readouterr().out)["methods"]
    for name in ("iterative", "coupled", "iterative-history"):
        diff = methods[name]["max_rel_diff"]
        assert diff["deflection"] < 1e-6 and diff["contact_force"] < 1e-6, (name, diff)


def test_a_surface_deck_keeps_its_mesh_through_the_results_file(tmp_path):
    from vbi.io.hdf5 import load_results, write_results
    from vbi.plots.crossing import _envelope_lines

    case = vbi.load_case(str(ROOT / "cases" / "3d-truck-two-girder-modes.yaml"))
    results = vbi.simulate(case)
    back = load_results(write_results(results, tmp_path / "deck.h5", case=case))
    np.testing.assert_array_equal(back.mesh_points, results.mesh_points)
    assert [k for k, _ in back.mesh_cells] == [k for k, _ in results.mesh_cells]
    for (_, a), (_, b) in zip(back.mesh_cells, results.mesh_cells, strict=True):
        np.testing.assert_array_equal(a, b)
    assert np.ptp(back.mesh_points[:, 1]) > 0  # a deck across its width, not a line
    lines = _envelope_lines(back, len(back.envelope.x))  # one envelope line per girder line
    assert len(lines) == len(np.unique(np.round(back.mesh_points[:, 1], 3))) > 1
    for idx in lines:
        assert np.all(np.diff(back.envelope.x[idx]) >= 0)


def test_sensors_across_an_imported_deck_read_the_surface_at_their_y():
    """Sensors at y on a mode-file surface: the two-girder deck is symmetric, so with the 3D
    truck on its centre line (smooth road) mirror sensors read the same deflection, and with
    the truck 0.6 m toward +y the sensor on that side reads more (the field is read at the
    sensor's y, not on the centre line)."""
    import vbi

    sensors = (
        "output.sensors=[{name: right, x: 10.0, y: -1.0}, {name: left, x: 10.0, y: 1.0},"
        " {name: centre, x: 10.0}]"
    )
    common = ["road={profile: smooth}", "solver.dt=0.004", sensors]
    path = str(Path(__file__).parent.parent / "cases" / "3d-truck-two-girder-modes.yaml")

    def peaks(lane):
        r = vbi.simulate(vbi.load_case(path, [f"bridge.lane={lane}", *common]))
        return {s.name: float(np.abs(s.deflection).max()) for s in r.sensors}

    centred = peaks(0.0)
    assert centred["left"] == pytest.approx(centred["right"], rel=1e-5)
    off = peaks(0.6)
    assert off["left"] > 1.1 * off["right"]
    assert off["right"] < off["centre"] < off["left"]
