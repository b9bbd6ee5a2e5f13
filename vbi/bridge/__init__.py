"""Beam finite-element bridges: mesh, Hermite elements, supports, damping, modes.

Public API (see docs/interfaces.md, "Bridge"): :func:`build_bridge` -> :class:`Bridge` — K, M,
C on the free DOFs, the interpolation and field operators, load vectors, static solution and
:meth:`Bridge.modes` -> :class:`Modes`. The validated input (``BeamSpec``, ``bridge_spec_from``,
``load_bridge``) is :mod:`vbi.input`; this package imports nothing of it.
"""

from vbi.bridge.model import QUANTITIES, Bridge, build_bridge
from vbi.bridge.modes import Modes, natural_modes

__all__ = ["QUANTITIES", "Bridge", "Modes", "build_bridge", "natural_modes"]
