"""The compiled banded march (:mod:`vbi.coupling.banded_step`, :mod:`vbi.bridge.lanes`).

On a banded bridge the Lagrange step's work over all DOFs (the prediction load, its solve,
the correction and the new rates) runs in compiled kernels where numba is installed, the
solves by the partitioned (Schur complement) method in eight lanes. Checked here against
independent references: the partitioned solve and the compiled inverse against LAPACK's
banded Cholesky (``dpbtrs``) and numpy; the whole march against the numpy/LAPACK path of the
same kernel on every branch (unilateral lift-off, generalised-α, a moving force beside a
truck, chunks that split the compiled loop), equal up to the round-off of another summation
order; and the choice between the paths (``VBI_JIT``), which depends on the case alone.
"""

from __future__ import annotations

import numpy as np
import pytest
import scipy.sparse as sp
from crossing import SS25, assert_same_march, make_case
from scipy.linalg import lapack

from vbi import jit
from vbi.bridge.solvers import BandedBridgeSolver, banded_inverse, to_banded_upper
from vbi.coupling import march
from vbi.errors import InputError
from vbi.prepare import prepare

pytest.importorskip("numba")

from vbi.bridge import lanes

#: 150 elements: 300 DOFs, above the dense limit, so the banded solver.
BANDED = {**SS25, "elements_per_span": 150, "damping": {"ratio": 0.03}}
BUMP = {"profile": "bump", "at": 3.0, "length": 1.0, "height": 0.08}
#: Round-off, relative to each quantity's largest value. The two paths solve K̂_b by two
#: exact methods (the partitioned solve and LAPACK's), whose results differ by up to
#: cond(K̂_b) ε (7.5e5 × 1.1e-16 here) each step; over the crossing that is 5e-11 in
#: displacement and contact force and 3e-10 in velocity and acceleration (measured). With
#: one solver for both, the kernels agree to 4e-12: a slip in their algebra would show at
#: 1e-6 or more.
TOL = (2e-10, 2e-9, 2e-9)
FORCE_TOL = 2e-10


def _spd_band(n: int, kd: int, seed: int) -> sp.csr_matrix:
    rng = np.random.default_rng(seed)
    off = [rng.uniform(-0.4, 0.4, n - k) / kd for k in range(1, kd + 1)]
    A = sp.diags(off, list(range(1, kd + 1)), shape=(n, n))
    return (A + A.T + sp.diags(rng.uniform(2.0, 3.0, n))).tocsr()


@pytest.mark.parametrize(("n", "kd"), [(7, 3), (40, 1), (121, 2), (301, 3), (2002, 3), (503, 5)])
def test_the_partitioned_solve_is_lapacks_banded_solve(n, kd):
    A = _spd_band(n, kd, seed=n + kd)
    U, info = lapack.dpbtrf(to_banded_upper(A, kd), lower=0)
    assert info == 0
    b = np.random.default_rng(n).normal(size=n)
    reference, _ = lapack.dpbtrs(U, b, lower=0)
    factor = lanes.lanes_of(to_banded_upper(A, kd))
    x = b.copy()
    lanes.solve(*factor.arrays(), x)
    assert np.abs(x - reference).max() <= 1e-13 * np.abs(reference).max()
    np.testing.assert_allclose(A @ x, b, rtol=0, atol=1e-12 * np.abs(b).max())
    again = b.copy()
    lanes.solve(*factor.arrays(), again)  # the scratch is left clean: the same bits
    np.testing.assert_array_equal(again, x)
    blocks = factor.starts.size
    assert blocks == (lanes.LANES if n >= 5 * kd * lanes.LANES else blocks)
    assert factor.lengths.sum() + (blocks - 1) * kd == n  # blocks and separators cover all


def test_the_compiled_inverse_is_the_banded_inverse():
    A = _spd_band(500, 3, seed=5)
    U, _ = lapack.dpbtrf(to_banded_upper(A, 3), lower=0)
    X = np.zeros((500, 500))
    lanes.inverse(np.ascontiguousarray(U), X)
    reference = banded_inverse(U)
    assert np.abs(X - reference).max() <= 1e-13 * np.abs(reference).max()
    np.testing.assert_allclose(X @ A.toarray(), np.eye(500), rtol=0, atol=1e-12)


def _marches(system, **options):
    out = {}
    for mode in ("0", "1"):
        with pytest.MonkeyPatch.context() as mp:
            mp.setenv("VBI_JIT", mode)
            out[mode] = march(system, "lagrange", **options)
    return out["0"], out["1"]


@pytest.mark.parametrize("newmark", ["average-acceleration", "generalized-alpha"])
def test_a_jumping_quarter_car_on_a_banded_beam_lifts_off_the_same_way(newmark):
    prep = prepare(
        make_case(
            bridge=BANDED,
            vehicles=[{"model": "quarter-car", "speed": 30.0, "start": -2.0}],
            road=BUMP,
            solver={"dt": 1e-3, "newmark": newmark},
        )
    )
    assert prep.system.nb > 200
    numpy_path, compiled = _marches(prep.system, chunk=100)  # chunks split the kernel's loop
    assert compiled.stats["bridge_solver"] == "banded"
    # the band factor, its partitioned factor and the vehicles'; one solve a step (the
    # correction from the held K̂_b⁻¹'s rows), the inverse, the vehicles' inverse
    assert (compiled.factorizations, numpy_path.factorizations) == (3, 2)
    assert compiled.solves == numpy_path.solves
    airborne = compiled.contact_force[:, 0] == 0.0
    assert airborne.sum() > 10 and not airborne[-1]  # it flew, and landed
    assert_same_march(numpy_path, compiled, TOL, FORCE_TOL)


def test_a_truck_and_a_moving_force_on_a_banded_beam_agree():
    vehicles = [
        {"model": "5-axle-articulated", "speed": 25.0, "start": -10.0},
        {
            "model": {"kind": "moving-force", "axles": [{"x": 0.0, "load": 1.0e5}]},
            "speed": 18.0,
            "start": 48.0,
            "direction": -1,
        },
    ]
    bridge = {**BANDED, "spans": [20.0, 25.0], "supports": ["pinned"] * 3}
    prep = prepare(
        make_case(
            bridge=bridge,
            vehicles=vehicles,
            road={"profile": "iso8608", "class": "B", "seed": 3},
            solver={"dt": 2e-3},
        )
    )
    numpy_path, compiled = _marches(prep.system, contact="bilateral")
    assert (compiled.contact_force[:, -1] == 1.0e5).all()  # the moving force is its load
    assert_same_march(numpy_path, compiled, TOL, FORCE_TOL)
    again = march(prep.system, "lagrange", contact="bilateral")  # VBI_JIT as set outside
    same_path = compiled if jit.wanted(prep.system.n_steps * prep.system.nb) else numpy_path
    np.testing.assert_array_equal(again.state, same_path.state)  # bit for bit, every time


def test_the_path_depends_on_the_case_and_the_setting_only(monkeypatch):
    monkeypatch.setenv("VBI_JIT", "0")
    assert not jit.wanted(1e12) and not jit.enabled()
    monkeypatch.setenv("VBI_JIT", "1")
    assert jit.wanted(0) and jit.enabled()
    monkeypatch.delenv("VBI_JIT")
    assert not jit.wanted(jit.WORK / 2) and jit.wanted(jit.WORK)
    monkeypatch.setenv("VBI_JIT", "auto")
    assert not jit.wanted(jit.WORK / 2) and jit.wanted(jit.WORK)
    monkeypatch.setenv("VBI_JIT", "maybe")
    with pytest.raises(InputError, match=r"VBI_JIT.*expected 0 \(never\), 1 \(always\) or auto"):
        jit.wanted(0)


def test_the_banded_solver_makes_its_inverse_by_either_path():
    prep = prepare(
        make_case(bridge=BANDED, vehicles=[{"model": "quarter-car", "speed": 20.0, "start": 0.0}])
    )
    bridge = prep.bridge
    a0, a1 = 1 / (0.25 * 1e-3**2), 0.5 / (0.25 * 1e-3)
    Khat = (bridge.K + a0 * bridge.M + a1 * bridge.C).tocsc()
    plain = BandedBridgeSolver(Khat, bridge.half_bandwidth)
    compiled = BandedBridgeSolver(Khat, bridge.half_bandwidth)
    compiled.compiled = True
    reference = plain.inverse
    assert np.abs(compiled.inverse - reference).max() <= 1e-13 * np.abs(reference).max()
    assert plain.solves == compiled.solves == 1  # made once, on first use
    assert compiled.inverse is compiled.inverse
