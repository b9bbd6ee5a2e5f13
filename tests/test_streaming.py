"""Bounded memory (issue 17): the march streams its steps to the reducer chunk by chunk.

Every method handed to a sink in small chunks gives the histories of its whole-history march
(the same arithmetic, so bit for bit or to round-off of a chunked multi-column solve); a run
through :func:`vbi.pipeline.run_prepared` (streamed) gives the results of the whole march fed
at once; a streaming march holds at most ``chunk + 1`` steps at once (an internal counter, and
the traced memory of a run far below its state history); the ``history_bytes`` check counts
what is held.
"""

from __future__ import annotations

import tracemalloc

import numpy as np
import pytest
from crossing import SS25, make_case

from vbi.coupling import METHODS, march
from vbi.coupling.errors import MarchFailed
from vbi.coupling.stream import Window
from vbi.pipeline import run_prepared
from vbi.reduce import reduce_results
from vbi.simulate import prepare

TRUCK = [{"model": "2-axle-rigid", "speed": 20.0, "start": -6.0}]
#: coupled re-factors every step: a shorter crossing
FAST = [{"model": "2-axle-rigid", "speed": 40.0, "start": -6.0}]
ROAD = {"profile": "iso8608", "class": "B", "seed": 4}


def _prep(elements=40, dt=2e-3, vehicles=TRUCK, newmark=None, **kw):
    bridge = dict(SS25, elements_per_span=elements, damping={"ratio": 0.02})
    solver = {"dt": dt} if newmark is None else {"dt": dt, "newmark": newmark}
    return prepare(make_case(bridge=bridge, vehicles=vehicles, road=ROAD, solver=solver, **kw))


def _streamed(system, method, chunk, **options):
    parts: list = []

    def sink(lo, states, forces):
        assert lo == sum(len(p[0]) for p in parts)  # in order, step 0 first, nothing skipped
        assert len(states) <= chunk + 1
        parts.append((states.copy(), forces.copy()))

    record = march(system, method, on_chunk=sink, chunk=chunk, **options)
    assert record.state is None and record.contact_force is None
    return np.concatenate([p[0] for p in parts]), np.concatenate([p[1] for p in parts])


@pytest.mark.parametrize(
    ("method", "elements", "rtol"),
    [
        ("lagrange", 40, 0.0),  # dense bridge solver
        ("lagrange", 120, 0.0),  # banded
        ("iterative", 40, 0.0),
        ("coupled", 10, 0.0),
        ("moving-force", 40, 1e-12),
        ("iterative-history", 40, 1e-12),
    ],
)
def test_a_march_streamed_in_small_chunks_equals_the_whole_history(method, elements, rtol):
    system = _prep(elements, vehicles=FAST if method == "coupled" else TRUCK).system
    whole = march(system, method)
    state, force = _streamed(system, method, chunk=7)
    assert state.shape == whole.state.shape and force.shape == whole.contact_force.shape
    for got, want in ((state, whole.state), (force, whole.contact_force)):
        scale = np.abs(want).max(axis=0, keepdims=True) + 1e-300
        assert np.abs(got - want).max() <= rtol * scale.max(), method
        assert (np.abs(got - want) <= rtol * scale).all(), method


@pytest.mark.parametrize("method", ["lagrange", "iterative", "moving-force", "iterative-history"])
def test_a_generalized_alpha_march_streamed_in_small_chunks_equals_the_whole_history(method):
    """The blended schemes read the previous step's forces: across chunk boundaries too.

    A dense Lagrange bridge takes the previous step's response K̂⁻¹Nᵀλ from its chunk's
    operators, or at a chunk's first step from K̂⁻¹ itself: the same number to round-off,
    which the accelerations (a0 = 4/Δt² ≈ 1e6) amplify; with the default chunk the streamed
    march is the whole march bit for bit."""
    newmark = {"scheme": "generalized-alpha", "rho_inf": 0.5}
    for elements in (40, 120) if method == "lagrange" else (40,):  # dense and banded
        system = _prep(elements, newmark=newmark).system
        assert system.newmark.blended
        whole = march(system, method)
        state, force = _streamed(system, method, chunk=7)
        for got, want, rtol in (
            (state[:, 0], whole.state[:, 0], 1e-12),
            (force, whole.contact_force, 1e-12),
            (state[:, 1:], whole.state[:, 1:], 1e-10),
        ):
            scale = np.abs(want).max(axis=0, keepdims=True) + 1e-300
            assert (np.abs(got - want) <= rtol * scale).all(), (method, elements)
        if method == "lagrange":
            state, force = _streamed(system, method, chunk=512)
            np.testing.assert_array_equal(state, whole.state)


def test_unilateral_lift_off_across_chunk_boundaries_is_unchanged():
    """A wheel that flies (unilateral contact re-marches from a chunk's first tension) gives
    the same histories whether the chunks are 512 steps or 5."""
    bump = {"profile": "bump", "at": 2.0, "length": 1.0, "height": 0.05}  # ~40 g crest
    case = make_case(
        vehicles=[{"model": "quarter-car", "speed": 20.0, "start": -2.0}],
        road=bump,
        solver={"dt": 1e-3, "contact": "unilateral"},
    )
    system = prepare(case).system
    whole = march(system, "lagrange", contact="unilateral")
    assert (whole.contact_force == 0.0).any()  # a wheel is airborne in some steps
    state, force = _streamed(system, "lagrange", chunk=5, contact="unilateral")
    np.testing.assert_array_equal(state, whole.state)
    np.testing.assert_array_equal(force, whole.contact_force)


def test_a_streamed_run_gives_the_results_of_the_whole_march():
    prep = _prep(output={"sensors": [{"name": "mid", "x": 12.5}], "every": 3})
    streamed = run_prepared(prep, "lagrange", chunk=11)
    whole = reduce_results(prep, march(prep.system, "lagrange"))
    for a, b in zip(streamed.sensors, whole.sensors, strict=True):
        for key in a.histories:
            np.testing.assert_array_equal(a.histories[key], b.histories[key], err_msg=key)
    np.testing.assert_array_equal(streamed.contact_force, whole.contact_force)
    np.testing.assert_array_equal(streamed.bridge_dofs, whole.bridge_dofs)
    np.testing.assert_array_equal(streamed.node_deflection, whole.node_deflection)
    np.testing.assert_array_equal(streamed.t_out, whole.t_out)
    for a, b in zip(streamed.vehicle_dofs, whole.vehicle_dofs, strict=True):
        np.testing.assert_array_equal(a, b)
    for key, e in streamed.envelope.quantities.items():
        f = whole.envelope.quantities[key]
        for part in ("dynamic_max", "dynamic_min", "static_max", "static_min"):
            np.testing.assert_array_equal(getattr(e, part), getattr(f, part), err_msg=key)
    assert streamed.summary()["sensors"] == whole.summary()["sensors"]
    assert streamed.bridge_dofs.shape[0] == len(range(0, streamed.steps + 1, 3))


def test_a_run_shorter_than_one_chunk_keeps_its_first_step():
    """The whole march in one chunk: the reducer keeps views of it (no copy), which the window
    must not overwrite afterwards."""
    prep = _prep(dt=1e-2)
    assert len(prep.contact.t) < 512
    streamed = run_prepared(prep, "lagrange")
    whole = reduce_results(prep, march(prep.system, "lagrange"))
    np.testing.assert_array_equal(streamed.contact_force, whole.contact_force)
    np.testing.assert_array_equal(streamed.bridge_dofs, whole.bridge_dofs)
    for a, b in zip(streamed.vehicle_dofs, whole.vehicle_dofs, strict=True):
        np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize("method", sorted(METHODS))
def test_a_streaming_method_holds_at_most_one_chunk_of_steps(method):
    system = _prep(10 if method == "coupled" else 40, vehicles=FAST).system
    impl = METHODS[method](system)
    assert impl.streams  # every built-in method streams
    impl.run(sink=lambda lo, s, f: None, chunk=16)
    assert impl.window.complete and impl.window.held <= 17 < system.n_steps


def test_without_a_sink_the_window_is_the_whole_history():
    system = _prep(vehicles=FAST).system
    impl = METHODS["lagrange"](system)
    result = impl.run()
    assert impl.window.held == system.n_steps + 1
    assert result.state.shape == (system.n_steps + 1, 3, system.n)


def test_the_traced_memory_of_a_streamed_run_is_far_below_its_state_history():
    """tracemalloc (numpy reports its buffers) over run_prepared: the streamed run's peak is a
    fraction of the (n_t, 3, n) state that a whole-history march allocates (the working
    memory of the Lagrange chunks and of the static reference's blocks is bounded)."""
    output = {"sensors": [{"name": "m", "x": 12.5}], "every": 50}
    slow = [{"model": "2-axle-rigid", "speed": 10.0, "start": -6.0}]
    prep = _prep(elements=100, dt=5e-4, vehicles=slow, output=output)
    n_t, n = len(prep.contact.t), prep.system.n
    state_bytes = n_t * 3 * n * 8
    tracemalloc.start()
    try:
        run_prepared(prep, "lagrange", chunk=64)
        _, streamed = tracemalloc.get_traced_memory()
        tracemalloc.reset_peak()
        march(prep.system, "lagrange")
        _, whole = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert whole >= state_bytes  # the check sees the history when it is held
    assert streamed < 0.4 * state_bytes, (streamed, state_bytes)


def test_a_divergence_is_found_in_its_chunk_at_its_step():
    t = np.arange(30) * 0.1
    seen = []
    window = Window(t, np.zeros((3, 2)), np.ones(1), 1.0, lambda lo, s, f: seen.append(lo), 8)
    with pytest.raises(MarchFailed, match=r"t = 1\.9 s \(step 19 of 29\): non-finite"):
        for lo, hi, state, force in window.chunks(8):
            state[1:] = 0.0
            force[1:] = 1.0
            if lo <= 19 < hi:
                state[19 - lo + 1, 2, 1] = np.nan
    assert seen == [0, 9]  # the chunks before it went to the sink, the bad one did not


def test_the_history_check_counts_what_a_streaming_run_holds():
    from vbi.coupling.stream import CHUNK
    from vbi.prepare import history_bytes

    whole = history_bytes(1e5, 900, 3, 10)
    held = history_bytes(1e5, 900, 3, 10, n_bridge_dof=800, every=100, window=CHUNK)
    # per step: 3 x 100 vehicle DOFs + 3 x 12 sensor outputs + 3 x 10 wheel histories;
    # every 100 steps 2 x 800 bridge values; the window of CHUNK + 1 steps of 3 x 900
    steps = 1e5 + 1
    assert held == 8 * (steps * (300 + 36 + 30) + 1001 * 1600 + (CHUNK + 1) * 2700)
    assert held < whole / 5
