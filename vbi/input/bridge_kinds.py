"""The kinds of bridge spec, tagged by ``kind:``: kind -> spec model.

Every bridge document names its kind (``kind: beam``, the default when the key is absent, so
that every file written before kinds existed stays valid). A new kind of bridge (modal,
grillage, plate) adds its spec model in a module of its own and registers it here, with
:func:`register_bridge_kind`; nothing else of the input layer changes. A kind whose document
refers to other files (``kind: modal`` names a parent bridge or a mode file) registers a
*loader* too: ``loader(doc, bridge_reference) -> spec`` resolves those references (relative
to the document; ``bridge_reference(doc, key)`` loads a bridge that a key names) and
validates; kinds without one are validated as they are written.

The registry takes a model or its ``"module:name"``: the built-in kinds other than the beam
are imported when a document of that kind is first read (a run on a beam does not build the
deck and modal specs).
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Iterator, Mapping, MutableMapping
from typing import TYPE_CHECKING, Any, Union

from vbi.input.bridge import BeamSpec
from vbi.spec import Spec

if TYPE_CHECKING:
    from typing import TypeAlias

    from vbi.input.grillage import GrillageSpec
    from vbi.input.modal import ModalSpec
    from vbi.input.plate import PlateSpec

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


class Registry(MutableMapping):
    """kind -> object; an entry given as ``"module:name"`` is imported when first looked up.

    Listing, counting and testing membership import nothing.
    """

    def __init__(self, entries: Mapping[str, Any]) -> None:
        self._entries = dict(entries)

    def __getitem__(self, kind: str) -> Any:
        value = self._entries[kind]
        if isinstance(value, str):
            module, _, name = value.partition(":")
            value = self._entries[kind] = getattr(importlib.import_module(module), name)
        return value

    def __setitem__(self, kind: str, value: Any) -> None:
        self._entries[kind] = value

    def __delitem__(self, kind: str) -> None:
        del self._entries[kind]

    def __contains__(self, kind: object) -> bool:
        return kind in self._entries

    def __iter__(self) -> Iterator[str]:
        return iter(self._entries)

    def __len__(self) -> int:
        return len(self._entries)

    def __repr__(self) -> str:
        return f"Registry({self._entries!r})"


#: kind -> spec model, in the order error messages list them.
BRIDGE_KINDS: MutableMapping[str, type[Spec]] = Registry(
    {
        "beam": BeamSpec,
        "modal": "vbi.input.modal:ModalSpec",
        "plate": "vbi.input.plate:PlateSpec",
        "grillage": "vbi.input.grillage:GrillageSpec",
    }
)

#: kind -> ``loader(doc) -> spec`` for kinds whose documents refer to other files.
BRIDGE_LOADERS: MutableMapping[str, Callable[[Any, Callable], Spec]] = Registry(
    {"modal": "vbi.input.modal:modal_spec_from"}
)

if TYPE_CHECKING:
    #: A validated bridge spec: the union of the registered kinds' models.
    BridgeSpec: TypeAlias = BeamSpec | ModalSpec | PlateSpec | GrillageSpec


def __getattr__(name: str) -> Any:
    if name == "BridgeSpec":  # the union of the kinds registered now (imports them)
        return Union[tuple(BRIDGE_KINDS.values())]  # noqa: UP007
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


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
    import difflib

    known = ", ".join(BRIDGE_KINDS)
    close = difflib.get_close_matches(str(kind), list(BRIDGE_KINDS), n=1)
    hint = f" (did you mean '{close[0]}'?)" if close else ""
    return None, f"unknown bridge kind {kind!r}{hint}; expected one of: {known}"
