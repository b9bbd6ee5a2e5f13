"""Bridge models by kind: the one place that knows which model a bridge spec builds.

``BRIDGE_MODELS[kind]`` is a builder ``builder(spec, sensors) -> Bridge`` (the protocol of
:mod:`vbi.bridge.protocol`); ``sensors`` are points (n, 2) in m that the model should resolve
exactly (a beam makes them mesh nodes), or None for the model's own default sensors. Points off
the deck are ignored by the builder (the caller reports them). A new model registers itself
here and touches nothing else.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from vbi.bridge.protocol import Bridge, as_points

__all__ = ["BRIDGE_CHECKS", "BRIDGE_MODELS", "BridgeBuilder", "build_bridge", "model_problems"]

#: ``builder(spec, sensors)``: sensors (n, 2) in m, or None for the model's default sensors.
BridgeBuilder = Callable[[Any, "np.ndarray | None"], Bridge]


def _beam(spec, sensors: np.ndarray | None) -> Bridge:
    """The beam finite-element model; sensors on the deck become mesh nodes."""
    from vbi.bridge.model import beam_default_sensors
    from vbi.bridge.model import build_bridge as build_beam

    if sensors is None:
        x = [p[0] for _, p in beam_default_sensors(spec.support_x)]
    else:
        length = spec.length
        x = [float(v) for v in as_points(sensors)[:, 0] if 0.0 <= v <= length]
    return build_beam(spec, extra_nodes=x)


def _beam_problems(spec) -> list[tuple[tuple, str]]:
    """What the beam model rejects in a valid spec: no free DOF, a damping mode beyond them."""
    from vbi.bridge.mesh import build_mesh
    from vbi.bridge.supports import free_dof_map

    mesh = build_mesh(spec)
    ndof = int(free_dof_map(mesh.n_nodes, mesh.support_nodes, spec.supports).max()) + 1
    if ndof < 1:
        key = "element_length" if spec.element_length is not None else "elements_per_span"
        return [((key,), "the mesh has no free DOF; use more elements per span")]
    damping = spec.damping
    if getattr(damping, "ratio", 0) > 0 and max(damping.modes) > ndof:
        return [
            (
                ("damping", "modes"),
                f"mode {max(damping.modes)} does not exist: the mesh has {ndof} DOFs",
            )
        ]
    return _section_scale_problems(spec, mesh) or _stiffness_problems(spec, ndof)


#: First natural frequencies (Hz) a beam's section may give: far beyond any bridge either
#: way, inside what double precision and the time step rules handle.
FREQUENCY_RANGE = (1e-4, 1e5)


def _section_scale_problems(spec, mesh) -> list[tuple[tuple, str]]:
    """Sections whose E I and mass per length overflow, or give a first frequency (of a
    simply supported span of the longest span's length) outside :data:`FREQUENCY_RANGE`."""
    with np.errstate(all="ignore"):
        ei, m = np.asarray(mesh.EI, float), np.asarray(mesh.mass_per_length, float)
        span = np.float64(max(spec.spans))  # numpy: an overflow is inf, not an exception
        f = (np.pi / span) ** 2 * np.sqrt(ei / m) / (2 * np.pi)
        kl3 = ei / span**3  # stiffness scale, N/m
        mass = m * span
    low, high = FREQUENCY_RANGE
    bad = ~(np.isfinite(f) & (f >= low) & (f <= high) & np.isfinite(kl3) & np.isfinite(mass))
    bad |= ~((ei > 0) & (m > 0) & (kl3 > 1e-290) & (mass > 1e-290))
    if not bad.any():
        return []
    i = int(np.argmax(bad))
    return [
        (
            ("section",),
            f"E I = {ei[i]:.3g} N m^2 and mass_per_length = {m[i]:.3g} kg/m give a first "
            f"frequency of {f[i]:.3g} Hz over a {span:g} m span, outside [{low:g}, {high:g}] "
            "Hz or beyond double precision: check the values and their units (E in Pa, "
            "I in m^4, mass in kg/m)",
        )
    ]


#: Largest beam (free DOFs) whose stiffness matrix is checked for near-mechanisms (dense).
STIFFNESS_CHECK_DOFS = 1500


def _stiffness_problems(spec, ndof: int) -> list[tuple[tuple, str]]:
    """A beam whose supports hold it so weakly that its stiffness matrix is singular in double
    precision (support springs of 1e-6 N/m): the static response does not exist."""
    if ndof > STIFFNESS_CHECK_DOFS:
        return []
    try:
        with np.errstate(all="ignore"):
            K = _beam(spec, None).K
            K = K.toarray() if hasattr(K, "toarray") else np.asarray(K)
            eig = np.linalg.eigvalsh(K)
    except (ValueError, ArithmeticError, np.linalg.LinAlgError) as exc:
        return [(("section",), f"the beam model cannot be built from these values: {exc}")]
    if not np.isfinite(eig).all() or eig.min() <= 1e-13 * np.abs(eig).max():
        return [
            (
                ("supports",),
                "the supports do not hold the beam (its stiffness matrix is singular: a "
                "mechanism, or support springs too soft against E I); use stiffer springs or "
                "pinned/fixed supports",
            )
        ]
    return []


def _modal(spec, sensors: np.ndarray | None) -> Bridge:
    """A bridge in modal coordinates: a vbi bridge reduced to its modes, or a mode file."""
    from vbi.bridge.modal import build_modal

    parent = None if spec.of is None else build_bridge(spec.of, sensors)
    return build_modal(spec, parent)


def _modal_problems(spec) -> list[tuple[tuple, str]]:
    """The parent's problems (at ``of``), then those of the modes."""
    from vbi.bridge.modal import modal_problems

    if spec.of is not None:
        problems = [(("of", *path), message) for path, message in model_problems(spec.of)]
        if problems:
            return problems
    return modal_problems(spec, None if spec.of is None else build_bridge(spec.of))


#: Bridge models by ``spec.kind``.
BRIDGE_MODELS: dict[str, BridgeBuilder] = {"beam": _beam, "modal": _modal}

#: ``problems(spec) -> [(key path, message), ...]``: what a kind's model rejects in a spec that
#: the input layer accepted, found without building the whole model (kinds without an entry
#: report their problems when they are built).
BRIDGE_CHECKS: dict[str, Callable[[Any], list[tuple[tuple, str]]]] = {
    "beam": _beam_problems,
    "modal": _modal_problems,
}


def model_problems(spec) -> list[tuple[tuple, str]]:
    """(key path in the bridge spec, message) of every problem the model of ``spec`` finds."""
    check = BRIDGE_CHECKS.get(getattr(spec, "kind", "beam"))
    return check(spec) if check is not None else []


def build_bridge(spec, sensors=None) -> Bridge:
    """Build the model of ``spec`` (dispatching on ``spec.kind``, ``"beam"`` if absent).

    Parameters
    ----------
    spec : bridge spec
        A validated spec with a ``kind`` tag.
    sensors : array_like (n, 2) or (n,), optional
        Sensor points (x, y) in m (or x only); None: the model's default sensors.

    Raises
    ------
    ValueError
        If no model is registered for the kind, or the model cannot be built.
    """
    kind = getattr(spec, "kind", "beam")
    try:
        builder = BRIDGE_MODELS[kind]
    except KeyError:
        raise ValueError(
            f"unknown bridge kind {kind!r}; known: {', '.join(BRIDGE_MODELS)}"
        ) from None
    points = None if sensors is None else as_points(sensors)
    try:  # models are immutable: the runs of a study share one (specs are frozen)
        key = (kind, spec, None if points is None else points.tobytes())
        hash(key)
    except TypeError:
        return builder(spec, points)
    model = _MODELS.get(key)
    if model is None or _BUILDERS.get(key) is not builder:
        model = builder(spec, points)
        if len(_MODELS) >= _CACHE_SIZE:
            oldest = next(iter(_MODELS))
            del _MODELS[oldest], _BUILDERS[oldest]
        _MODELS[key], _BUILDERS[key] = model, builder
    return model


#: The last models built, by (kind, spec, sensor points); a mode file is read once per
#: process and spec (a file rewritten under the same name while a process runs is not seen).
_MODELS: dict = {}
_BUILDERS: dict = {}
_CACHE_SIZE = 8
