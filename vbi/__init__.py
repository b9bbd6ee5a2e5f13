"""vbi: vehicle-bridge interaction simulator.

Beam finite-element bridges, the general articulated road vehicle, road profiles and
their coupling in time, for dynamic amplification factors, contact forces and responses.
SI units throughout (m, kg, s, N, Pa).

>>> import vbi
>>> case = vbi.load_case("cases/2-axle-truck-ss-25m.yaml")      # doctest: +SKIP
>>> results = vbi.simulate(case)                                 # doctest: +SKIP
>>> results.summary()["sensors"]["midspan"]["deflection"]["daf"]  # doctest: +SKIP
"""

from typing import Any

from vbi.errors import InputError, Problem, RunError

__version__ = "0.1.0"

__all__ = [
    "InputError",
    "Problem",
    "Results",
    "RunError",
    "__version__",
    "build_bridge",
    "build_road",
    "build_vehicles",
    "load_case",
    "load_results",
    "simulate",
    "write_results",
]

#: Names re-exported lazily (their modules import scipy, h5py and friends): name -> module.
_LAZY = {
    "Results": "vbi.results",
    "build_bridge": "vbi.bridge",
    "build_road": "vbi.road",
    "build_vehicles": "vbi.vehicle",
    "load_case": "vbi.checks",
    "load_results": "vbi.io.hdf5",
    "simulate": "vbi.simulate",
    "write_results": "vbi.io.hdf5",
}


def __getattr__(name: str) -> Any:
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(_LAZY[name]), name)
    raise AttributeError(f"module 'vbi' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(_LAZY))
