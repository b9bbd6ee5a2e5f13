"""Bridge files: YAML documents -> validated bridge specs (:mod:`vbi.input.bridge_kinds`).

A bridge is referred to by a library name (``ss-25m``, a file in ``bridges/``) or by a path.
The checks that need the numeric model (a beam with at least one free DOF, damping modes that
exist in the mesh) are made above the models, by :func:`vbi.checks.check_bridge`.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import TYPE_CHECKING

from vbi.config import Document, KeyPath, load_document, validate
from vbi.input.bridge_kinds import BRIDGE_KINDS, BRIDGE_LOADERS, bridge_kind

if TYPE_CHECKING:
    from vbi.input.bridge_kinds import BridgeSpec

__all__ = ["bridge_reference", "bridge_spec_from", "load_bridge"]


def bridge_spec_from(doc: Document) -> BridgeSpec:
    """Validate a bridge document (a whole file or an inline mapping in a case).

    Parameters
    ----------
    doc : Document
        The bridge's mapping; its ``kind`` (default ``beam``) chooses the spec model.

    Returns
    -------
    BridgeSpec
        With ``name`` set to the file's stem when the document has none.

    Raises
    ------
    InputError
        One problem per mistake, with file, key path, expectation (with units) and line.
    """
    kind, problem = bridge_kind(doc.data) if isinstance(doc.data, Mapping) else ("beam", None)
    if problem is not None:
        raise doc.error(("kind",), problem)
    loader = BRIDGE_LOADERS.get(kind)
    if loader is not None:
        spec = loader(doc, bridge_reference)
    else:
        spec = validate(BRIDGE_KINDS[kind], doc)
    if spec.name is None and doc.path is not None and not doc.prefix:
        spec = spec.model_copy(update={"name": doc.path.stem})
    return spec


def load_bridge(ref: str, referrer: Document | None = None, at: KeyPath = ()) -> BridgeSpec:
    """Read and validate a bridge by library name or path (the checks of the spec only).

    Parameters
    ----------
    ref : str
        A name from ``bridges/`` (``"ss-25m"``) or a path to a YAML file (relative to the
        referring file, then to the working directory).
    referrer : Document, optional
        The document that names the bridge (for relative paths and error messages).
    at : tuple
        Key path of the reference inside ``referrer``.

    Raises
    ------
    InputError
        If the bridge cannot be found or is invalid.
    """
    return bridge_spec_from(load_document(ref, "bridge", referrer, at))


def bridge_reference(doc: Document, key: str) -> BridgeSpec:
    """The bridge that ``doc[key]`` names: a library name, a path (relative to ``doc``'s
    file) or an inline mapping, validated (a bridge kind that refers to another bridge, as
    ``kind: modal`` with ``of``, resolves it with this)."""
    ref = doc.data[key]
    if isinstance(ref, str):
        return load_bridge(ref, doc, (key,))
    return bridge_spec_from(doc.sub(key))
