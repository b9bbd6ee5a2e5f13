"""3D vehicles across decks: wheels at (x, y), lanes, per-girder responses, the methods.

A 3D truck centred on a symmetric grillage over a smooth road loads both sides alike: no roll,
mirror-image girder responses. In a lane off the centre its wheels sit at the lane's centre
line ± half their track: the outer girder's static response then equals an independent static
solve with the wheels placed here from the vehicle's geometry. Lagrange, iterative and
coupled marches agree on a deck, and Lagrange factors the bridge once.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse.linalg as spla
from crossing import make_case

from vbi.coupling import march
from vbi.simulate import prepare, simulate
from vbi.vehicle import build_vehicles

L, E, G = 20.0, 3.5e10, 1.46e10
Y = (-3.0, -1.0, 1.0, 3.0)


def deck(n=10, **kw):
    return {
        "kind": "grillage",
        "spans": [L],
        "supports": ["pinned", "pinned"],
        "elements_per_span": n,
        "girders": [
            {
                "y": y,
                "E": E,
                "I": 0.4,
                "G": G,
                "J": 0.05,
                "mass_per_length": 6000.0,
                "torsion_mass": 800.0,
            }
            for y in Y
        ],
        "slab": {"E": E, "G": G, "I": 0.22**3 / 12, "J": 0.22**3 / 6},
        "deck": {"y_min": -4.5, "y_max": 4.5},
        "lanes": [{"centre": -2.0, "width": 3.5}, {"centre": 2.0, "width": 3.5}],
        "damping": {"ratio": 0.02},
        **kw,
    }


SENSORS = {"sensors": [{"name": f"g{g}", "x": L / 2, "girder": g} for g in (1, 2, 3, 4)]}
TRUCK = "5-axle-articulated-3d"


def rel(a, b):
    return np.abs(a - b).max() / np.abs(b).max()


def test_a_centred_3d_truck_on_a_symmetric_deck_does_not_roll():
    case = make_case(
        bridge=deck(),
        vehicles=[{"model": TRUCK, "speed": 20.0, "start": -1.0}],
        solver={"dt": 2.5e-3},
        output=SENSORS,
    )
    r = simulate(case)
    for a, b in (("g1", "g4"), ("g2", "g3")):
        for key in ("deflection", "moment", "deflection_static"):
            x, y = getattr(r.sensor(a), key), getattr(r.sensor(b), key)
            assert rel(x, y) < 1e-9, (a, b, key)
    (names,), (dofs,) = r.vehicle_dof_names, r.vehicle_dofs
    pitch = np.abs(dofs[:, 0, names.index("theta_T")]).max()
    for roll in ("beta_T", "beta_S"):  # the paper's roll angles of tractor and trailer
        assert np.abs(dofs[:, 0, names.index(roll)]).max() < 1e-9 * pitch, roll
    forces = r.contact_force
    left = [i for i, w in enumerate(r.wheels) if w.side == "left"]
    right = [i for i, w in enumerate(r.wheels) if w.side == "right"]
    assert rel(forces[:, left], forces[:, right]) < 1e-9


def test_an_off_centre_truck_loads_the_outer_girder_as_an_independent_static_solve():
    case = make_case(
        bridge=deck(),
        vehicles=[{"model": TRUCK, "speed": 20.0, "start": -1.0, "lane": 1}],
        solver={"dt": 2.5e-3},
        output=SENSORS,
    )
    prep = prepare(case)
    r = simulate(case)
    # the wheels from the vehicle's geometry: lane 1's centre line (y = −2 m) ± half tracks
    models = build_vehicles(case.vehicles[0].spec)
    k = len(r.t) // 2
    points, loads = [], []
    for model, motion in zip(models, prep.motions, strict=True):
        x = motion.front_position(r.t[k]) - model.wheel_offset
        y = -2.0 + np.asarray(model.wheel_lateral)
        for xi, yi, p in zip(x, y, model.static_wheel_loads(case.gravity), strict=True):
            if 0 <= xi <= L:
                points.append((xi, yi))
                loads.append(p)
    bridge = prep.bridge
    rows = bridge.contact_rows(np.array(points))
    f = np.zeros(bridge.ndof)
    np.add.at(f, rows.dofs, -np.array(loads)[:, None] * rows.w)
    u = spla.spsolve(bridge.K.tocsc(), f)
    at = np.array([[L / 2, y] for y in Y])
    for g, (w, m) in enumerate(
        zip(bridge.operator(at, "deflection") @ u, bridge.operator(at, "moment") @ u, strict=True)
    ):
        s = r.sensor(f"g{g + 1}")
        assert s.deflection_static[k] == pytest.approx(w, rel=1e-9)
        assert s.moment_static[k] == pytest.approx(m, rel=1e-9)
    # the outer girder under the lane carries the most; the DAF is reported per girder
    summary = r.summary()["sensors"]
    peaks = [abs(summary[f"g{g}"]["moment"]["static_extreme_nm"]) for g in (1, 2, 3, 4)]
    assert peaks[0] > peaks[1] > peaks[2] > peaks[3]
    for g in (1, 2, 3, 4):
        assert summary[f"g{g}"]["deflection"]["daf"] > 0.9
        assert summary[f"g{g}"]["moment"]["daf"] is not None


def test_lagrange_iterative_and_coupled_agree_on_a_deck_and_lagrange_factors_once():
    case = make_case(
        bridge=deck(6),
        vehicles=[{"model": TRUCK, "speed": 22.0, "start": -1.0, "y": -1.2}],
        road={"profile": "iso8608", "class": "B", "seed": 5},
        solver={"dt": 4e-3},
        output=SENSORS,
    )
    prep = prepare(case)
    ref = march(prep.system, "lagrange")
    assert ref.factorizations == 2  # the bridge's K̂ and the vehicles', whatever the steps
    coupled = march(prep.system, "coupled")
    assert rel(coupled.q, ref.q) < 1e-8
    assert rel(coupled.contact_force, ref.contact_force) < 1e-8
    iterative = march(prep.system, "iterative", tolerance=1e-10)
    assert rel(iterative.contact_force, ref.contact_force) < 1e-9
    assert rel(iterative.q, ref.q) < 1e-9
    assert iterative.factorizations == 2


def test_lanes_and_girders_are_checked_against_the_bridge():
    from vbi.errors import InputError

    with pytest.raises(InputError, match="defines 2 lane"):
        prepare(
            make_case(
                bridge=deck(),
                vehicles=[{"model": TRUCK, "speed": 20.0, "start": -1.0, "lane": 3}],
                output=SENSORS,
            )
        )
    with pytest.raises(InputError, match="has 4 girders"):
        prepare(
            make_case(
                bridge=deck(),
                vehicles=[{"model": TRUCK, "speed": 20.0, "start": -1.0}],
                output={"sensors": [{"name": "g5", "x": 10.0, "girder": 5}]},
            )
        )
    with pytest.raises(InputError, match="leaves the deck"):
        prepare(
            make_case(
                bridge=deck(),
                vehicles=[{"model": TRUCK, "speed": 20.0, "start": -1.0, "y": 4.0}],
                output=SENSORS,
            )
        )


def test_a_plate_deck_exports_its_surface_and_plots_its_deflection_map(tmp_path):
    from meshio.xdmf import TimeSeriesReader

    from vbi.io.export import write_xdmf

    plate = {
        "kind": "plate",
        "spans": [12.0],
        "width": 8.0,
        "supports": ["simple", "simple"],
        "elements_per_span": 6,
        "elements_across": 4,
        "section": {"E": 3.0e10, "thickness": 0.5, "density": 2400.0},
    }
    case = make_case(
        bridge=plate,
        vehicles=[{"model": TRUCK, "speed": 20.0, "start": -1.0, "y": 1.0}],
        solver={"dt": 5e-3},
        output={"sensors": [{"name": "mid", "x": 6.0, "y": 1.0}]},
    )
    r = simulate(case)
    xdmf, _ = write_xdmf(r, tmp_path / "deck.xdmf")
    with TimeSeriesReader(xdmf) as reader:
        points, cells = reader.read_points_cells()
        # quads of the grid, with a grid line at the sensor's y
        assert cells[0].type == "quad" and cells[0].data.shape == (6 * 5, 4)
        assert points[:, 1].min() == -4.0 and points[:, 1].max() == 4.0
        k = reader.num_steps // 2
        _, data, _ = reader.read_data(k)
        np.testing.assert_array_equal(data["deflection"], r.node_deflection[k])
    # the sensor at a grid node reads the exported node's deflection
    node = np.flatnonzero((points[:, 0] == 6.0) & (points[:, 1] == 1.0))
    assert node.size == 1
    np.testing.assert_allclose(
        r.sensor("mid").deflection[k], r.node_deflection[k][node[0]], rtol=1e-12
    )
    # vbi plot's deck map: at the output time of the largest deflection anywhere on the deck
    pytest.importorskip("matplotlib")
    from vbi.plots.crossing import draw

    fig = draw(r, "deck")
    w = np.asarray(r.node_deflection)
    k_peak = int(np.unravel_index(np.argmax(np.abs(w)), w.shape)[0])
    assert f"t = {r.t_out[k_peak]:.3f} s" in fig.texts[0].get_text()
    assert len(fig.axes) == 2  # the map and its colour bar


def test_a_2d_truck_shared_over_two_tracks_halves_each_wheel():
    """On a beam (which ignores y) the shared truck is the truck; on the deck its halves sit
    at ±track/2, mirror girders alike when centred."""
    truck = {"model": "2-axle-rigid", "speed": 20.0, "start": -1.0}
    beam = {
        "spans": [L],
        "supports": ["pinned", "pinned"],
        "elements_per_span": 10,
        "section": {"E": E, "I": 1.6, "mass_per_length": 24000.0},
    }
    out = {"sensors": [{"name": "mid", "x": L / 2}]}
    one = simulate(make_case(bridge=beam, vehicles=[truck], solver={"dt": 4e-3}, output=out))
    two = simulate(
        make_case(bridge=beam, vehicles=[dict(truck, tracks=1.8)], solver={"dt": 4e-3}, output=out)
    )
    assert rel(two.sensor("mid").deflection, one.sensor("mid").deflection) < 1e-9
    pairs = two.contact_force[:, 0::2] + two.contact_force[:, 1::2]
    assert rel(pairs, one.contact_force) < 1e-9
    assert rel(two.contact_force[:, 0::2], two.contact_force[:, 1::2]) < 1e-12
    on_deck = make_case(
        bridge=deck(), vehicles=[dict(truck, tracks=1.8)], solver={"dt": 4e-3}, output=SENSORS
    )
    from vbi.prepare import plan

    lateral = np.concatenate(plan(on_deck).lateral)  # left, right of each axle
    np.testing.assert_allclose(lateral, [0.9, -0.9, 0.9, -0.9])
    r = simulate(on_deck)
    assert rel(r.sensor("g1").deflection, r.sensor("g4").deflection) < 1e-9
    from vbi.errors import InputError

    with pytest.raises(InputError, match="own wheel tracks"):
        prepare(make_case(bridge=deck(), vehicles=[dict(truck, model=TRUCK, tracks=1.8)]))


def test_a_deck_reduced_to_all_its_modes_is_the_deck():
    """kind: modal of a plate with every mode kept marches as the plate (a change of basis)."""
    plate = {
        "kind": "plate",
        "spans": [10.0],
        "width": 6.0,
        "supports": ["simple", "simple"],
        "elements_per_span": 4,
        "elements_across": 2,
        "section": {"E": 3.0e10, "thickness": 0.4, "density": 2400.0},
        "lanes": [{"centre": -1.5, "width": 3.0}],
    }
    from vbi.bridge.plate import build_plate
    from vbi.input.plate import PlateSpec

    ndof = build_plate(PlateSpec(**plate), [[5.0, -1.5]]).ndof
    runs = []
    for bridge in (plate, {"kind": "modal", "of": plate, "modes": ndof}):
        case = make_case(
            bridge=bridge,
            vehicles=[{"model": TRUCK, "speed": 20.0, "start": -1.0, "lane": 1}],
            solver={"dt": 4e-3},
            output={"sensors": [{"name": "s", "x": 5.0, "y": -1.5}]},
        )
        runs.append(simulate(case))
    full, modal = runs
    assert rel(modal.sensor("s").deflection, full.sensor("s").deflection) < 1e-8
    assert rel(modal.sensor("s").m_x, full.sensor("s").m_x) < 1e-8
    assert rel(modal.contact_force, full.contact_force) < 1e-9
