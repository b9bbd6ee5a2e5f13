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


def _plate(spec, sensors: np.ndarray | None) -> Bridge:
    """A Bogner–Fox–Schmit plate deck; grid lines run through the sensors."""
    from vbi.bridge.plate import build_plate

    return build_plate(spec, sensors)


def _grillage(spec, sensors: np.ndarray | None) -> Bridge:
    """A grillage of girders and transverse members; the sensors' x become stations."""
    from vbi.bridge.grillage import build_grillage

    return build_grillage(spec, sensors)


def _grillage_problems(spec) -> list[tuple[tuple, str]]:
    from vbi.bridge.grillage import grillage_problems

    return grillage_problems(spec)


#: Bridge models by ``spec.kind``.
BRIDGE_MODELS: dict[str, BridgeBuilder] = {
    "beam": _beam,
    "modal": _modal,
    "plate": _plate,
    "grillage": _grillage,
}

#: ``problems(spec) -> [(key path, message), ...]``: what a kind's model rejects in a spec that
#: the input layer accepted, found without building the whole model (kinds without an entry
#: report their problems when they are built).
BRIDGE_CHECKS: dict[str, Callable[[Any], list[tuple[tuple, str]]]] = {
    "beam": _beam_problems,
    "modal": _modal_problems,
    "grillage": _grillage_problems,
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
