"""A new bridge kind touches its own module and the registries only.

This file adds a second bridge model, a simply supported beam in modal coordinates with the
exact sine modes, through the public contracts alone (a spec registered with
:func:`vbi.input.register_bridge_kind`, a model implementing :class:`vbi.bridge.protocol.Bridge`
registered in :data:`vbi.bridge.registry.BRIDGE_MODELS`), runs a crossing of a moving force
over it, and gets Frýba's closed form of the same truncated modal series.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
import pytest
import scipy.sparse as sp
from crossing import fryba_deflection, make_case, moving_force

from vbi.bridge.modes import Modes
from vbi.bridge.protocol import Bridge, ContactRows, ExportMesh, Extent, as_points
from vbi.bridge.registry import BRIDGE_MODELS
from vbi.bridge.solvers import DenseBridgeSolver
from vbi.input import BRIDGE_KINDS, register_bridge_kind
from vbi.simulate import simulate
from vbi.spec import Positive, PositiveInt, Spec


class SineModalSpec(Spec):
    """A simply supported prismatic beam described by its first ``modes`` sine modes."""

    kind: Literal["sine-modal"]
    name: str | None = None
    length: Positive("m")
    EI: Positive("N m^2")
    mass_per_length: Positive("kg/m")
    modes: PositiveInt = 4


class SineModalBridge:
    """u = modal coordinates q_j of φ_j(x) = √(2/(mL)) sin(jπx/L) (mass-normalised)."""

    def __init__(self, spec: SineModalSpec):
        self.name = "sine-modal"
        self.L, self.EI, self.m = spec.length, spec.EI, spec.mass_per_length
        self.j = np.arange(1, spec.modes + 1, dtype=float)
        self.k = self.j * np.pi / self.L  # wave numbers (1/m)
        self.omega = self.k**2 * np.sqrt(self.EI / self.m)  # rad/s
        self.ndof = spec.modes
        self.K = sp.csc_matrix(sp.diags(self.omega**2))
        self.M = sp.csc_matrix(sp.identity(self.ndof))
        self.C = sp.csc_matrix((self.ndof, self.ndof))
        self.quantities = {"deflection": "m", "moment": "N m"}
        self.dof_names = tuple(f"q{int(j)}" for j in self.j)
        self.dof_units = ("m kg^0.5",) * self.ndof

    @property
    def extent(self) -> Extent:
        return Extent(0.0, self.L, 0.0, 0.0)

    @property
    def length(self) -> float:
        return self.L

    def _phi(self, x: np.ndarray, derivative: int = 0) -> np.ndarray:
        a = np.sqrt(2.0 / (self.m * self.L))
        arg = np.outer(x, self.k)
        return {
            0: a * np.sin(arg),
            1: a * self.k * np.cos(arg),
            2: -a * self.k**2 * np.sin(arg),
        }[derivative]

    def on_deck(self, points) -> np.ndarray:
        x = as_points(points)[:, 0]
        return (x >= 0.0) & (x <= self.L)

    def contact_rows(self, points) -> ContactRows:
        x = as_points(points)[:, 0]
        if not self.on_deck(points).all():
            raise ValueError("points off the deck")
        dofs = np.broadcast_to(np.arange(self.ndof), (x.size, self.ndof)).copy()
        return ContactRows(dofs, self._phi(x), self._phi(x, 1))

    def operator(self, points, quantity: str) -> sp.csr_matrix:
        x = as_points(points)[:, 0]
        rows = self._phi(x) if quantity == "deflection" else self.EI * self._phi(x, 2)
        return sp.csr_matrix(rows)

    def default_sensors(self):
        return (("midspan", (0.5 * self.L, 0.0)),)

    def export_mesh(self) -> ExportMesh:
        x = np.linspace(0.0, self.L, 21)
        points = np.column_stack([x, np.zeros_like(x), np.zeros_like(x)])
        cells = np.column_stack([np.arange(20), np.arange(1, 21)])
        return ExportMesh(points, (("line", cells),), sp.csr_matrix(self._phi(x)))

    def effective_solver(self, Khat):
        return DenseBridgeSolver(Khat)

    def modes(self, n: int) -> Modes:
        return Modes(self.omega[:n] / (2 * np.pi), np.eye(self.ndof)[:, :n])


@pytest.fixture
def sine_modal_kind():
    """The toy kind registered for one test (both registries restored afterwards)."""
    register_bridge_kind("sine-modal", SineModalSpec)
    BRIDGE_MODELS["sine-modal"] = lambda spec, sensors: SineModalBridge(spec)
    yield
    del BRIDGE_KINDS["sine-modal"], BRIDGE_MODELS["sine-modal"]


L, EI, MU, P, V = 25.0, 3.5e10 * 1.3901, 18358.0, 100e3, 30.0


def test_a_toy_modal_bridge_conforms_to_the_protocol():
    spec = SineModalSpec(kind="sine-modal", length=L, EI=EI, mass_per_length=MU)
    assert isinstance(SineModalBridge(spec), Bridge)


def test_a_moving_force_over_a_toy_modal_bridge_gives_frybas_closed_form(sine_modal_kind):
    n_modes, dt = 4, 2.5e-4
    case = make_case(
        bridge={"kind": "sine-modal", "length": L, "EI": EI, "mass_per_length": MU},
        vehicles=[{"model": moving_force(P), "speed": V, "start": 0.0}],
        solver={"dt": dt},
        output={"sensors": [{"name": "mid", "x": L / 2}, {"name": "q", "x": L / 4}]},
    )
    results = simulate(case)
    on = results.t <= L / V
    for sensor in results.sensors:
        exact = fryba_deflection(sensor.x, results.t[on], L, EI, MU, P, V, n_modes=n_modes)
        error = np.abs(sensor.deflection[on] - exact).max() / np.abs(exact).max()
        assert error < 2e-4, (sensor.name, error)  # Newmark O(dt²) phase error only
        # the static reference is the same truncated series: −Σ P φ_j(x_s) φ_j(V t) / ω_j²
        model = SineModalBridge(case.bridge)
        lines = model._phi(np.array([sensor.x])) * model._phi(V * results.t[on]) / model.omega**2
        np.testing.assert_allclose(
            sensor.deflection_static[on], -P * lines.sum(axis=1), rtol=1e-10, atol=1e-15
        )
    mid = results.sensor("mid")  # PL³/48EI to the truncation of four modes (0.23 %)
    assert -mid.deflection_static.min() == pytest.approx(P * L**3 / (48 * EI), rel=3e-3)
    summary = results.summary()["sensors"]["mid"]
    assert set(summary) == {"x_m", "deflection", "moment", "acceleration"}
    assert results.bridge_dof_names == ("q1", "q2", "q3", "q4")
    assert results.mesh_points.shape == (21, 3)


def test_the_toy_crossing_converges_at_newmarks_second_order(sine_modal_kind):
    errors = []
    for dt in (1e-3, 5e-4, 2.5e-4):
        case = make_case(
            bridge={"kind": "sine-modal", "length": L, "EI": EI, "mass_per_length": MU},
            vehicles=[{"model": moving_force(P), "speed": V, "start": 0.0}],
            solver={"dt": dt},
            output={"sensors": [{"name": "mid", "x": L / 2}]},
        )
        r = simulate(case)
        on = r.t <= L / V
        exact = fryba_deflection(L / 2, r.t[on], L, EI, MU, P, V, n_modes=4)
        errors.append(np.abs(r.sensor("mid").deflection[on] - exact).max())
    rate = np.polyfit(np.log([1e-3, 5e-4, 2.5e-4]), np.log(errors), 1)[0]
    assert 1.8 < rate < 2.2, (rate, errors)


def test_the_toy_kind_is_refused_once_unregistered():
    from vbi.errors import InputError

    with pytest.raises(InputError, match="unknown bridge kind 'sine-modal'"):
        make_case(
            bridge={"kind": "sine-modal", "length": L, "EI": EI, "mass_per_length": MU},
            vehicles=[{"model": moving_force(P), "speed": V, "start": 0.0}],
        )
