"""Frozen regression baselines: every example case in cases/ gives the numbers it gave.

``baselines/cases.json`` holds the summaries (DAF and extremes at every sensor, contact-force
extremes of every wheel) that each case of ``cases/`` produced when the baselines were frozen
(December 2026, before the contracts of issue 11 were redrawn; the refactor reproduced them to
the last bit). A change of the numerics that moves any of them beyond round-off fails here and
must be explained (and the baselines re-frozen) in the same commit.

Re-frozen for issue 12: moments now come from element end forces (exact statics) and the
summaries gain the shear DAF; deflections, accelerations and contact forces did not move.

Re-frozen for issue 16, ``3d-truck-two-tracks.yaml`` alone: the case is now what its header
always said (a coherent class C pair with a 30 mm step under the right track, written with
the new ``track: right`` of a component), no longer independent tracks with a 15 mm bump.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

import vbi

ROOT = Path(__file__).resolve().parent.parent
BASELINES = json.loads((Path(__file__).parent / "baselines" / "cases.json").read_text())
#: Relative tolerance: round-off of BLAS builds and of the CPU kernels OpenBLAS picks at run
#: time (its DYNAMIC_ARCH builds differ in summation order between CPUs), nothing more.
RTOL = 1e-9
#: Accelerations are second differences of displacements (ü₁ = (u₁ − u₀)/(βΔt²) − …): the
#: displacements' round-off comes back amplified, 1.5e-8 seen between two CPUs on the moving
#: sprung mass, whose bridge accelerations are small against its deflection rate.
RTOL_ACCELERATION = 1e-7


def close(a, b, where: str) -> None:
    if isinstance(a, dict):
        assert a.keys() == b.keys(), where
        for k in a:
            close(a[k], b[k], f"{where}.{k}")
    elif isinstance(a, list):
        assert len(a) == len(b), where
        for i, (x, y) in enumerate(zip(a, b, strict=True)):
            close(x, y, f"{where}[{i}]")
    elif isinstance(a, float) and not math.isnan(a):
        rtol = RTOL_ACCELERATION if ".acceleration." in where else RTOL
        assert b == pytest.approx(a, rel=rtol, abs=1e-300), where
    elif isinstance(a, float):
        assert math.isnan(b), where
    else:
        assert a == b, where


def test_every_example_case_has_a_baseline():
    assert sorted(BASELINES) == sorted(p.name for p in (ROOT / "cases").glob("*.yaml"))


@pytest.mark.parametrize("name", sorted(BASELINES))
def test_case_reproduces_its_baseline(name):
    summary = vbi.simulate(vbi.load_case(str(ROOT / "cases" / name))).summary()
    summary = json.loads(json.dumps(summary))  # the baseline's types (NaN kept)
    frozen = BASELINES[name]
    for key in ("steps", "dt_s", "lift_off", "sensors", "wheels"):
        close(frozen[key], summary[key], f"{name}: {key}")
