"""Never a silent wrong answer from the time integration (#17, first part).

- The stability limit Ω_crit = 1/√(γ/2 − β) of conditionally stable Newmark pairs, checked on
  a single-DOF oscillator against the closed form;
- a case whose time step exceeds the limit (the bridge's highest mode included) is refused
  before it marches, naming the largest stable step; without ``solver.dt`` a stable step is
  chosen; γ < ½ is refused at any step;
- a march that diverges anyway is a failed run (exit 1, one line saying what and when), solo,
  in lockstep and in a batch, never a result.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from crossing import make_case

import vbi
import vbi.prepare
from vbi.batch import RunTask, run_batch
from vbi.cli import main
from vbi.config import load_document
from vbi.coupling import march
from vbi.coupling.errors import MarchFailed
from vbi.coupling.lockstep import march_lockstep
from vbi.errors import InputError, RunError
from vbi.integrate import NewmarkCoefficients, NewmarkParameters
from vbi.prepare import prepare
from vbi.simulate import simulate
from vbi.timestep import STABILITY_MARGIN, highest_angular_frequency

TRUCK = [{"model": "2-axle-rigid", "speed": 22.0, "start": -6.0}]
COARSE = {  # a 25 m span with 6 elements: its highest mode is low enough to march stably
    "spans": [25.0],
    "supports": ["pinned", "pinned"],
    "elements_per_span": 6,
    "section": {"E": 3.5e10, "I": 1.3901, "mass_per_length": 18358.0},
    "damping": {"ratio": 0.02},
}


def growth(gamma: float, beta: float, omega_dt: float, steps: int = 4000) -> float:
    """Amplitude after ``steps`` free-vibration steps of ẍ + x = 0 (ω = 1) from x = 1."""
    nm = NewmarkCoefficients(omega_dt, gamma, beta)
    u, v, a = 1.0, 0.0, -1.0
    peak = 1.0
    for _ in range(steps):
        u1 = (nm.a0 * u + nm.a2 * v + nm.a3 * a) / (1.0 + nm.a0)
        v, a = nm.update(u1, u, v, a)
        u = u1
        peak = max(peak, abs(u))
    return peak


@pytest.mark.parametrize(("gamma", "beta"), [(0.5, 1 / 6), (0.5, 0.01), (0.5, 0.2)])
def test_the_critical_step_of_newmark_is_the_closed_form(gamma, beta):
    params = NewmarkParameters(gamma, beta)
    crit = params.critical_dt(1.0)  # Ω_crit for ω = 1 rad/s
    assert crit == pytest.approx(1 / math.sqrt(gamma / 2 - beta), rel=1e-14)
    if (gamma, beta) == (0.5, 1 / 6):
        assert crit == pytest.approx(2 * math.sqrt(3), rel=1e-14)
    assert growth(gamma, beta, 0.99 * crit) < 1.5  # bounded just below the limit
    assert growth(gamma, beta, 1.01 * crit) > 1e6  # geometric growth just above it


def test_average_acceleration_has_no_limit():
    assert NewmarkParameters(0.5, 0.25).critical_dt(1e6) == math.inf
    assert growth(0.5, 0.25, 50.0) == pytest.approx(1.0, abs=1e-9)


def test_a_step_beyond_the_limit_is_refused_with_the_largest_stable_step():
    case = vbi.load_case("cases/2-axle-truck-ss-25m.yaml", ["solver.newmark=linear-acceleration"])
    with pytest.raises(InputError) as info:
        prepare(case)
    (problem,) = info.value.problems
    assert problem.path == ("solver", "dt")
    omega = highest_angular_frequency(prepare_bridge(case).K, prepare_bridge(case).M)
    limit = STABILITY_MARGIN * 2 * math.sqrt(3) / omega
    assert f"{limit:.3g} s" in problem.message and "bridge's highest mode" in problem.message
    assert "use dt <= 1e-05 s" in problem.message  # the nice step below 1.49e-5 s


def prepare_bridge(case):
    from vbi.bridge.registry import build_bridge

    return build_bridge(case.bridge, [[12.5, 0.0]])


def test_gamma_below_one_half_is_refused_at_any_step():
    case = make_case(vehicles=TRUCK, solver={"dt": 1e-5, "newmark": {"gamma": 0.3, "beta": 0.1}})
    with pytest.raises(InputError, match=r"solver\.newmark: Newmark gamma = 0\.3 < 0\.5"):
        prepare(case)


def test_a_stable_linear_acceleration_run_agrees_with_average_acceleration():
    dt = 2e-4
    case = make_case(bridge=COARSE, vehicles=TRUCK, solver={"dt": dt})
    limit = 0.9 * 2 * math.sqrt(3) / highest_angular_frequency(*_km(case))
    assert dt < limit
    lin = simulate(make_case(bridge=COARSE, vehicles=TRUCK,
                             solver={"dt": dt, "newmark": "linear-acceleration"}))  # fmt: skip
    avg = simulate(case)
    a, b = lin.sensor("midspan").deflection, avg.sensor("midspan").deflection
    assert np.abs(a - b).max() < 2e-3 * np.abs(b).max()  # both O(dt²), different constants


def _km(case):
    bridge = prepare(case).bridge
    return bridge.K, bridge.M


def test_without_dt_a_stable_step_is_chosen():
    case = make_case(bridge=COARSE, vehicles=TRUCK, solver={"newmark": "linear-acceleration"})
    prep = prepare(case)
    limit = 0.9 * 2 * math.sqrt(3) / highest_angular_frequency(prep.bridge.K, prep.bridge.M)
    assert prep.dt <= limit
    assert prep.dt < prepare(make_case(bridge=COARSE, vehicles=TRUCK)).dt  # lowered
    assert np.isfinite(simulate(case).sensor("midspan").deflection).all()


@pytest.fixture
def no_stability_check(monkeypatch):
    """Let an unstable scheme through the checks, to see what the march does with it."""
    monkeypatch.setattr(vbi.prepare, "stability_limit", lambda *a: (math.inf, "", 0.0))


def test_a_diverged_march_is_a_failed_run_not_a_result(no_stability_check):
    case = vbi.load_case("cases/2-axle-truck-ss-25m.yaml", ["solver.newmark=linear-acceleration"])
    with pytest.raises(RunError, match=r"the march diverged at t = [0-9.]+ s \(step \d+ of \d+\)"):
        simulate(case)
    with pytest.raises(RunError, match="diverged"):
        simulate(case, coupling="moving-force")
    with pytest.raises(RunError, match=r"diverged|did not converge"):  # it fails either way
        simulate(case, coupling="iterative")


def test_the_cli_exits_1_with_one_line(no_stability_check, capsys):
    code = main(["run", "cases/2-axle-truck-ss-25m.yaml", "--no-output",
                 "--set", "solver.newmark=linear-acceleration"])  # fmt: skip
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 1 and len(err) == 1 and "diverged" in err[0] and "Traceback" not in err[0]


def test_lockstep_names_the_run_that_diverged(no_stability_check):
    stable = prepare(make_case(vehicles=TRUCK, solver={"dt": 2e-3}))
    nm = stable.system.newmark
    unstable = type(stable.system)(
        **{**stable.system.__dict__, "newmark": NewmarkCoefficients(nm.dt, 0.5, 0.01)}
    )
    with pytest.raises(MarchFailed, match="diverged"):
        march(unstable, "lagrange")
    good = prepare(make_case(vehicles=[{**TRUCK[0], "speed": 20.0}], solver={"dt": 2e-3}))
    unstable_good = type(good.system)(
        **{**good.system.__dict__, "newmark": NewmarkCoefficients(nm.dt, 0.5, 0.01)}
    )
    with pytest.raises(
        MarchFailed, match=r"run [01] of the lockstep group diverged at t = [0-9.]+"
    ):
        march_lockstep([unstable_good, unstable])  # checked chunk by chunk: the march stops


def test_a_batch_records_diverged_runs_as_failed(no_stability_check):
    bridge = load_document("ss-25m", "bridge").data
    truck = load_document("2-axle-rigid", "vehicle").data

    def task(i, newmark):
        case = {
            "name": f"s-{i}",
            "bridge": bridge,
            "vehicles": [{"model": truck, "speed": 20.0 + i, "start": -8.0}],
            "solver": {"dt": 2e-3, "newmark": newmark},
            "output": {"sensors": [{"name": "s", "x": 12.5}]},
        }
        return RunTask(i, case, "<study>", None, 7)

    tasks = [task(0, "average-acceleration"), task(1, "linear-acceleration"),
             task(2, "linear-acceleration"), task(3, "average-acceleration")]  # fmt: skip
    outcomes = run_batch(tasks)
    assert [o.ok for o in outcomes] == [True, False, False, True]
    for o in outcomes[1:3]:
        assert "diverged" in o.error and o.summary is None
    for o in (outcomes[0], outcomes[3]):
        assert 1.0 < o.summary["sensors"]["s"]["deflection"]["daf"] < 1.5
