"""Vehicle files -> validated specs: ``vehicle_spec_from``, ``load_vehicle``.

A vehicle is referenced from a case by a library name (``vbi/vehicle/library/NAME.yaml``) or a
path relative to the referring file. A ``towed.vehicle`` may itself be such a reference.
Besides the key-by-key checks of :mod:`vbi.input.vehicle`, a vehicle must stand on a rigid
road: that check needs the vehicle's model and is made above the models
(:func:`vbi.checks.check_vehicle`).
"""

from __future__ import annotations

import difflib
from collections.abc import Mapping

from vbi.config import Document, load_document, validate
from vbi.errors import excerpt
from vbi.input.vehicle import KIND_MODELS

__all__ = ["load_vehicle", "vehicle_spec_from"]


def _kind_model(doc: Document):
    kinds = ", ".join(KIND_MODELS)
    if not isinstance(doc.data, Mapping):
        raise doc.error((), "expected a mapping of keys (a vehicle)")
    kind = doc.data.get("kind")
    if kind is None:
        raise doc.error(("kind",), f"required key is missing; one of: {kinds}")
    if not isinstance(kind, str) or kind not in KIND_MODELS:
        close = difflib.get_close_matches(str(kind), list(KIND_MODELS), n=1)
        hint = f"; did you mean '{close[0]}'?" if close else f"; expected one of: {kinds}"
        raise doc.error(("kind",), f"unknown vehicle kind {excerpt(kind)}{hint}")
    return KIND_MODELS[kind]


def _resolve_towed(doc: Document) -> Document:
    """Replace a ``towed.vehicle`` reference by the validated spec it names."""
    towed = doc.data.get("towed")
    if not isinstance(towed, Mapping) or not isinstance(towed.get("vehicle"), str):
        return doc
    at = ("towed", "vehicle")
    spec = load_vehicle(towed["vehicle"], referrer=doc, at=at)
    if getattr(spec, "towed", None) is not None:
        raise doc.error(at, "a towed vehicle cannot tow another one")
    data = dict(doc.data)
    data["towed"] = {**towed, "vehicle": spec}
    return Document(data, doc.source, doc.path, doc.lines, doc.prefix)


def _dimensions(doc: Document) -> int | None:
    value = doc.data.get("dimensions", 2)
    return value if value in (2, 3) and not isinstance(value, bool) else None


def vehicle_spec_from(doc: Document):
    """Validate a vehicle (sub)document into its spec (the model of its ``kind``).

    Parameters
    ----------
    doc : vbi.config.Document
        The vehicle's mapping, from a file or inline in a case.

    Returns
    -------
    VehicleSpec
        Frozen; ``name`` defaults to the file's stem.

    Raises
    ------
    vbi.errors.InputError
        With file, key path, expected value (with units) and line for every problem found.
    """
    model = _kind_model(doc)
    doc = _resolve_towed(doc)
    spec = validate(model, doc, context={"dimensions": _dimensions(doc)})
    if spec.name is None and doc.path is not None and not doc.prefix:
        spec = spec.model_copy(update={"name": doc.path.stem})
    return spec


def load_vehicle(ref: str, referrer: Document | None = None, at: tuple = ()):
    """Read and validate the vehicle named by ``ref`` (library name or path).

    Parameters
    ----------
    ref : str
        A library name (``vbi vehicle --help`` lists them) or a YAML path, relative to the
        referring file when there is one.
    referrer, at :
        The document and key path where the reference was written (for errors).
    """
    return vehicle_spec_from(load_document(ref, "vehicle", referrer, at))
