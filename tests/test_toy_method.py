"""A new coupling method touches its own module and the registry only.

This file writes moving forces on :class:`vbi.coupling.method.CouplingMethod` (the vehicles'
initial contact forces, constant, on the bridge marched alone with its own effective solver),
registers it in :data:`vbi.coupling.METHODS`, and runs a case file with ``solver.coupling``
naming it: the results equal those of the built-in ``moving-force`` method to round-off, and
its work is counted where it happens.
"""

from __future__ import annotations

import numpy as np
import pytest
from crossing import make_case

from vbi.coupling import METHODS
from vbi.coupling.method import CouplingMethod
from vbi.simulate import simulate

TRUCK = [{"model": "2-axle-rigid", "speed": 22.0, "start": -6.0}]


class ConstantLoads(CouplingMethod):
    """Each wheel's force held at its value at t = 0 (the static load on a smooth road)."""

    name = "constant-loads"

    def march(self) -> None:
        sy, nm, c = self.system, self.system.newmark, self.system.contact
        nb = sy.nb
        solver = self.track(sy.effective_solver((sy.Kb + nm.a0 * sy.Mb + nm.a1 * sy.Cb).tocsc()))
        loads = self.contact_force[0]
        for k in range(1, self.n_steps + 1):
            u, v, a = self.state[k - 1, :, :nb]
            f = np.zeros(nb)
            np.add.at(f, c.dofs[k].ravel(), -(c.w[k] * loads[:, None]).ravel())
            rhs = f + sy.Mb @ (nm.a0 * u + nm.a2 * v + nm.a3 * a)
            rhs += sy.Cb @ (nm.a1 * u + nm.a4 * v + nm.a5 * a)
            u1 = solver.solve(rhs)
            self.state[k, 0, :nb] = u1
            self.state[k, 1, :nb], self.state[k, 2, :nb] = nm.update(u1, u, v, a)
            self.state[k, :, nb:] = self.state[0, :, nb:]  # the vehicles on a rigid road
            self.contact_force[k] = loads
            self.step_done(k)


@pytest.fixture
def constant_loads():
    METHODS["constant-loads"] = ConstantLoads
    yield
    del METHODS["constant-loads"]


def test_a_method_written_on_the_base_class_runs_a_case(constant_loads):
    calls = []
    mine = simulate(
        make_case(vehicles=TRUCK, solver={"dt": 2e-3, "coupling": "constant-loads"}),
        progress=lambda done, total: calls.append((done, total)),
    )
    builtin = simulate(make_case(vehicles=TRUCK, solver={"dt": 2e-3, "coupling": "moving-force"}))
    assert mine.coupling == "constant-loads" and calls[-1] == (mine.steps, mine.steps)
    ref = builtin.sensor("midspan")
    # accelerations, a0 (u1 - u0) + ... with a0 = 4/dt², amplify round-off by 1e6
    for key, rtol in (("deflection", 1e-10), ("moment", 1e-10), ("acceleration", 1e-7)):
        got, want = getattr(mine.sensor("midspan"), key), getattr(ref, key)
        assert np.abs(got - want).max() <= rtol * np.abs(want).max(), key
    np.testing.assert_allclose(mine.contact_force, builtin.contact_force, rtol=1e-10)
    # the bridge solver's factorisation is the method's work (the vehicles need none)
    assert mine.factorizations == 1
    assert mine.summary()["sensors"]["midspan"]["deflection"]["daf"] == pytest.approx(
        builtin.summary()["sensors"]["midspan"]["deflection"]["daf"], rel=1e-10
    )


def test_an_unregistered_method_is_an_input_error_at_solver_coupling():
    from vbi.errors import InputError

    with pytest.raises(InputError, match=r"solver\.coupling: unknown coupling 'constant-loads'"):
        simulate(make_case(vehicles=TRUCK, solver={"dt": 2e-3, "coupling": "constant-loads"}))
