"""Contracts of issue 11: the bridge-solver strategy, declared method options, the shared
lifecycle (final progress call, work counters where the work happens), typed method errors,
and the bridge protocol that the rest of vbi sees."""

from __future__ import annotations

import subprocess
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg
import scipy.sparse as sp
from crossing import SS25, make_case
from scipy.linalg import lapack

import vbi.bridge.solvers as solvers
from vbi import jit
from vbi.bridge.protocol import Bridge, BridgeSolver, ContactRows, ExportMesh
from vbi.bridge.registry import BRIDGE_MODELS, build_bridge
from vbi.bridge.solvers import BandedBridgeSolver, DenseBridgeSolver
from vbi.coupling import (
    METHODS,
    CouplingMethod,
    MarchFailed,
    MethodNotApplicable,
    MethodOptionError,
    march,
    method_options,
    options_from,
)
from vbi.simulate import prepare

ROOT = Path(__file__).resolve().parents[1]
TRUCK = [{"model": "2-axle-rigid", "speed": 20.0, "start": -5.0}]


@pytest.fixture(scope="module")
def prep():
    return prepare(make_case(vehicles=TRUCK, solver={"dt": 4e-3}))


def effective(bridge, dt=4e-3):
    a0, a1 = 1 / (0.25 * dt**2), 0.5 / (0.25 * dt)
    return (bridge.K + a0 * bridge.M + a1 * bridge.C).tocsc()


# ---------------------------------------------------------------- solver strategy


def test_dense_and_banded_solvers_agree_and_count_their_work(prep):
    Khat = effective(prep.bridge)
    rhs = np.random.default_rng(1).normal(size=(Khat.shape[0], 3))
    dense = DenseBridgeSolver(Khat)
    banded = BandedBridgeSolver(Khat, prep.bridge.half_bandwidth)
    exact = np.linalg.solve(Khat.toarray(), rhs)
    for solver in (dense, banded):
        assert isinstance(solver, BridgeSolver)
        assert solver.n == Khat.shape[0] and solver.factorizations == 1
        before = solver.solves
        x = solver.solve(rhs)
        assert solver.solves == before + 1
        assert np.abs(x - exact).max() <= 1e-12 * np.abs(exact).max()
        assert np.allclose(solver.inverse, np.linalg.inv(Khat.toarray()), rtol=0, atol=1e-14)
    assert (dense.name, dense.predicts_by_inverse) == ("dense", True)
    assert (banded.name, banded.predicts_by_inverse) == ("banded", False)


@pytest.mark.parametrize(("n", "kd"), [(1, 0), (2, 1), (9, 3), (120, 3), (80, 11)])
def test_the_banded_inverse_is_the_solve_of_the_identity(n, kd):
    """solvers.banded_inverse (row by row) against LAPACK's dpbtrs (column by column)."""
    rng = np.random.default_rng(n + kd)
    A = np.diag(np.full(n, 2.0 * kd + 1.0))
    for k in range(1, kd + 1):
        off = rng.random(n - k)
        A += np.diag(off, k) + np.diag(off, -k)
    factor, info = lapack.dpbtrf(solvers.to_banded_upper(sp.csc_matrix(A), kd), lower=0)
    assert info == 0
    reference = lapack.dpbtrs(factor, np.eye(n, order="F"), lower=0)[0]
    inverse = solvers.banded_inverse(factor)
    assert np.abs(inverse - reference).max() <= 1e-14 * np.abs(reference).max()
    assert np.abs(inverse @ A - np.eye(n)).max() <= 1e-14


def test_the_beam_chooses_its_solver_by_the_measured_rule(prep, monkeypatch):
    Khat = effective(prep.bridge)
    assert Khat.shape[0] <= solvers.DENSE_LIMIT
    assert prep.bridge.effective_solver(Khat).name == "dense"
    monkeypatch.setattr(solvers, "DENSE_LIMIT", Khat.shape[0] - 1)
    assert prep.bridge.effective_solver(Khat).name == "banded"
    monkeypatch.setattr(solvers, "INVERSE_LIMIT", 0)
    assert prep.bridge.effective_solver(Khat).inverse is None


def test_no_type_switch_or_literal_stencil_width_in_the_kernels():
    pattern = r"isinstance\([^)]*Solver|n_w, 4\b|4 \* (n_w|m)\b|repeat\([^)]*, 4\)|\*x.shape, 4"
    out = subprocess.run(
        ["grep", "-rnE", pattern, "vbi/coupling", "vbi/contact.py"],
        cwd=ROOT,
        capture_output=True,
        text=True,
    )
    assert out.stdout == ""


# ---------------------------------------------------------------- options


def test_declared_options_and_an_unknown_option_is_an_error_naming_it(prep):
    iterative = ("tolerance", "max_iterations", "relaxation", "on_nonconvergence", "contact")
    assert method_options("iterative") == iterative
    assert method_options("iterative-history") == iterative
    for name in ("lagrange", "coupled", "moving-force"):
        assert method_options(name) == ("contact",)
        with pytest.raises(MethodOptionError, match=r"'lagrange'|'coupled'|'moving-force'") as e:
            march(prep.system, name, tolerance=1e-6)
        assert "'tolerance'" in str(e.value) and "it takes: contact" in str(e.value)
    with pytest.raises(MethodOptionError, match="'unilateral' or 'bilateral'"):
        march(prep.system, "lagrange", contact="none")
    with pytest.raises(MethodOptionError, match="'tolerence'; it takes: tolerance, max_it"):
        march(prep.system, "iterative", tolerence=1e-6)
    with pytest.raises(MethodOptionError, match="on_nonconvergence"):
        march(prep.system, "iterative", on_nonconvergence="ignore")
    assert isinstance(MethodOptionError("x"), TypeError)


def test_the_pipeline_takes_each_method_its_own_options(prep):
    solver = prep.case.solver
    assert options_from("lagrange", solver) == {"contact": "unilateral"}
    assert options_from("iterative", solver) == {
        "tolerance": solver.tolerance,
        "max_iterations": solver.max_iterations,
        "relaxation": solver.relaxation,
        "on_nonconvergence": solver.on_nonconvergence,
        "contact": solver.contact,
    }


# ---------------------------------------------------------------- lifecycle


@pytest.mark.parametrize("name", list(METHODS))
def test_every_method_sends_its_final_progress_call(prep, name):
    calls = []
    march(prep.system, name, progress=lambda done, total: calls.append((done, total)))
    n = prep.system.n_steps
    assert calls and calls[-1] == (n, n)
    assert all(0 < done <= total == n for done, total in calls)


def counting(monkeypatch, module, attr, counts):
    real = getattr(module, attr)

    def wrapper(*args, **kwargs):
        counts[attr] = counts.get(attr, 0) + 1
        return real(*args, **kwargs)

    monkeypatch.setattr(module, attr, wrapper)


@pytest.mark.parametrize("name", list(METHODS))
def test_work_counters_equal_the_factorisations_performed(prep, name, monkeypatch):
    counts: dict[str, int] = {}
    counting(monkeypatch, scipy.linalg, "cho_factor", counts)
    counting(monkeypatch, lapack, "dpbtrf", counts)
    counting(monkeypatch, np.linalg, "inv", counts)
    import scipy.sparse.linalg as spla

    counting(monkeypatch, spla, "splu", counts)
    result = march(prep.system, name)
    performed = (
        counts.get("cho_factor", 0)
        + counts.get("dpbtrf", 0)
        + counts.get("splu", 0)
        # the KKT inverse (iterative with unilateral contact, the default, uses K̂_v's Cholesky)
        + (1 if name in ("iterative-history", "moving-force") else 0)
    )
    assert result.factorizations == performed
    assert result.solves >= 1
    if name == "coupled":
        assert result.factorizations == result.solves == prep.system.n_steps


def test_iteration_counters_and_sweeps(prep):
    it = march(prep.system, "iterative")
    assert it.sweeps is None and it.iterations.sum() >= prep.system.n_steps
    hist = march(prep.system, "iterative-history")
    assert hist.sweeps == hist.stats["sweeps"] >= 2 and hist.iterations is None
    warn = march(prep.system, "iterative-history", max_iterations=1, on_nonconvergence="warn")
    assert len(warn.warnings) == 1 and "did not converge" in warn.warnings[0]


def test_banded_solves_are_counted_where_they_happen(monkeypatch):
    monkeypatch.setattr(solvers, "DENSE_LIMIT", 0)
    p = prepare(make_case(vehicles=TRUCK, solver={"dt": 4e-3}))
    result = march(p.system, "lagrange")
    # the band factor and the vehicles' (and the partitioned factor on the compiled path)
    compiled = jit.wanted(p.system.n_steps * p.system.nb)
    assert result.stats["bridge_solver"] == "banded"
    assert result.factorizations == (3 if compiled else 2)
    # the inverse, one solve a step (K̂⁻¹Nᵀλ from the inverse's rows), the vehicles' inverse
    assert p.system.n_steps < result.solves < 2 * p.system.n_steps
    monkeypatch.setattr(solvers, "INVERSE_LIMIT", 0)
    unheld = march(p.system, "lagrange")
    # one gather solve per chunk, two solves a step, the vehicles' inverse
    assert unheld.solves >= 2 * p.system.n_steps
    np.testing.assert_allclose(
        unheld.contact_force, result.contact_force, rtol=0, atol=1e-9 * result.contact_force.max()
    )


def test_a_method_registered_from_outside_runs_on_the_base_class(prep):
    class Frozen(CouplingMethod):
        """Nothing moves: the state at t = 0 held (a trivial method for the registry)."""

        name = "frozen"

        def march(self):
            self.state[1:] = self.state[0]
            self.contact_force[1:] = self.contact_force[0]
            for k in range(1, self.n_steps + 1):
                self.step_done(k)

    METHODS["frozen"] = Frozen
    try:
        calls = []
        result = march(prep.system, "frozen", progress=lambda d, t: calls.append(d))
        assert result.method == "frozen" and calls[-1] == prep.system.n_steps
        assert np.array_equal(result.state[-1], result.state[0])
        with pytest.raises(MethodOptionError, match="takes no options"):
            march(prep.system, "frozen", relaxation=0.5)
    finally:
        del METHODS["frozen"]


# ---------------------------------------------------------------- typed errors


def test_a_method_that_cannot_run_a_case_says_so_with_its_key_path():
    mass = {"model": {"kind": "moving-mass", "mass": 5750.0}, "speed": 20.0, "start": 0.0}
    p = prepare(make_case(vehicles=[mass], solver={"dt": 4e-3}))
    for name in ("coupled", "iterative-history"):
        with pytest.raises(MethodNotApplicable, match="needs a tyre at every wheel") as e:
            march(p.system, name)
        assert e.value.key_path == ("solver", "coupling")


def test_a_singular_matrix_is_a_numerical_failure_not_an_input_error(prep, monkeypatch):
    def singular(*args, **kwargs):
        raise np.linalg.LinAlgError("Singular matrix")

    monkeypatch.setattr(scipy.linalg, "cho_factor", singular)
    with pytest.raises(MarchFailed, match="failed numerically: Singular matrix"):
        march(prep.system, "lagrange")
    assert not issubclass(MarchFailed, ValueError)


# ---------------------------------------------------------------- bridge protocol


def test_the_beam_implements_the_protocol(prep):
    bridge = prep.bridge
    assert isinstance(bridge, Bridge)
    assert BRIDGE_MODELS["beam"] is not None
    assert tuple(bridge.extent) == (0.0, bridge.length, 0.0, 0.0)
    pts = np.array([[-1.0, 0.0], [0.0, 0.0], [12.5, 0.3], [25.0, 0.0], [25.1, 0.0]])
    assert bridge.on_deck(pts).tolist() == [False, True, True, True, False]
    rows = bridge.contact_rows(pts[1:4])
    assert isinstance(rows, ContactRows) and rows.dofs.shape == rows.w.shape == rows.dw.shape
    dofs, w = bridge.interpolation(pts[1:4, 0], 0)
    _, dw = bridge.interpolation(pts[1:4, 0], 1)
    assert np.array_equal(rows.dofs, dofs) and np.array_equal(rows.w, w)
    assert np.array_equal(rows.dw, dw)
    with pytest.raises(ValueError, match="on the bridge"):
        bridge.contact_rows(pts[:1])
    assert dict(bridge.quantities) == {
        "deflection": "m", "rotation": "rad", "moment": "N m", "shear": "N",
        "reaction": "N", "curvature": "1/m",
    }  # fmt: skip
    assert bridge.default_sensors() == (("midspan", (12.5, 0.0)),)
    from vbi.io.layout import node_dof_map

    # named w[i] / theta[i] after their node i (the results file's dof_map reads them back)
    np.testing.assert_array_equal(
        node_dof_map(bridge.dof_names, bridge.node_x.size), bridge.dof_map
    )
    assert bridge.dof_units == tuple("m" if n[0] == "w" else "rad" for n in bridge.dof_names)
    mesh = bridge.export_mesh()
    assert isinstance(mesh, ExportMesh) and mesh.points.shape == (bridge.node_x.size, 3)
    assert mesh.cells[0][0] == "line" and mesh.cells[0][1].shape == (bridge.node_x.size - 1, 2)
    u = np.random.default_rng(0).normal(size=bridge.ndof)
    assert np.allclose(mesh.deflection @ u, bridge.operator(bridge.node_x, "deflection") @ u)
    moment = bridge.operator(pts[1:4], "moment")  # points (x, y): y ignored on a beam
    assert sp.issparse(moment) and moment.shape == (3, bridge.ndof)
    assert (moment != bridge.operator(pts[1:4, 0], "moment")).nnz == 0


def test_the_registry_builds_a_beam_with_sensors_as_nodes():
    spec = make_case(vehicles=TRUCK).bridge
    bridge = build_bridge(spec, sensors=[[7.77, 0.0], [30.0, 0.0]])  # off the deck: ignored
    assert np.any(bridge.node_x == 7.77)
    assert np.any(build_bridge(spec).node_x == 12.5)
    with pytest.raises(ValueError, match="unknown bridge kind 'truss'"):
        build_bridge(type("Spec", (), {"kind": "truss"})())
    assert SS25["spans"] == [25.0]
