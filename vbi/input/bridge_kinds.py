"""The kinds of bridge spec, tagged by ``kind:``: kind -> spec model.

Every bridge document names its kind (``kind: beam``, the default when the key is absent, so
that every file written before kinds existed stays valid). A new kind of bridge (modal,
grillage, plate) adds its spec model in a module of its own and registers it here, with
:func:`register_bridge_kind`; nothing else of the input layer changes. A kind whose document
refers to other files (``kind: modal`` names a parent bridge or a mode file) registers a
*loader* too: ``loader(doc, bridge_reference) -> spec`` resolves those references (relative
to the document; ``bridge_reference(doc, key)`` loads a bridge that a key names) and
validates; kinds without one are validated as they are written.
"""

from __future__ import annotations

import difflib
from collections.abc import Callable, Mapping
from typing import Any, TypeAlias

from vbi.input.bridge import BeamSpec
from vbi.input.grillage import GrillageSpec
from vbi.input.modal import ModalSpec, modal_spec_from
from vbi.input.plate import PlateSpec
from vbi.spec import Spec

__all__ = [
    "BRIDGE_KINDS",
    "BRIDGE_LOADERS",
    "DEFAULT_BRIDGE_KIND",
    "BridgeSpec",
    "bridge_kind",
    "register_bridge_kind",
]

#: The kind of a bridge document without ``kind:``.
DEFAULT_BRIDGE_KIND = "beam"

#: kind -> spec model, in the order error messages list them.
BRIDGE_KINDS: dict[str, type[Spec]] = {
    "beam": BeamSpec,
    "modal": ModalSpec,
    "plate": PlateSpec,
    "grillage": GrillageSpec,
}

#: kind -> ``loader(doc) -> spec`` for kinds whose documents refer to other files.
BRIDGE_LOADERS: dict[str, Callable[[Any, Callable], Spec]] = {"modal": modal_spec_from}

#: A validated bridge spec: the union of the registered kinds' models.
BridgeSpec: TypeAlias = BeamSpec | ModalSpec | PlateSpec | GrillageSpec


def register_bridge_kind(
    kind: str, model: type[Spec], loader: Callable[[Any, Callable], Spec] | None = None
) -> None:
    """Make ``kind:`` ``kind`` validate into ``model`` (a :class:`~vbi.spec.Spec` whose
    ``kind`` field is ``Literal[kind]``), by ``loader(doc, bridge_reference)`` if given (it
    resolves the document's references, then validates)."""
    BRIDGE_KINDS[kind] = model
    if loader is not None:
        BRIDGE_LOADERS[kind] = loader


def bridge_kind(data: Any) -> tuple[str | None, str | None]:
    """(kind, problem) of a bridge mapping: the kind's name, or None and the message for the
    ``kind`` key (an unknown kind, listing the known ones)."""
    kind = data.get("kind", DEFAULT_BRIDGE_KIND) if isinstance(data, Mapping) else None
    if kind is None:
        kind = DEFAULT_BRIDGE_KIND
    if isinstance(kind, str) and kind in BRIDGE_KINDS:
        return kind, None
    known = ", ".join(BRIDGE_KINDS)
    close = difflib.get_close_matches(str(kind), list(BRIDGE_KINDS), n=1)
    hint = f" (did you mean '{close[0]}'?)" if close else ""
    return None, f"unknown bridge kind {kind!r}{hint}; expected one of: {known}"
