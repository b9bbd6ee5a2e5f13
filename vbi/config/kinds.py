"""The kinds of input file ``vbi validate`` recognises, detected from their top-level keys."""

from __future__ import annotations

import importlib
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

from vbi.config.documents import Document

__all__ = ["KINDS", "Kind", "detect_kind", "register_kind"]


@dataclass(frozen=True)
class Kind:
    """A kind of input file that ``vbi validate`` recognises.

    Attributes
    ----------
    name : str
        "bridge", "vehicle", "profile", "case", "study".
    detect : callable
        ``detect(data) -> bool`` on the file's top-level mapping.
    check : str
        ``"module:function"``; the function takes a :class:`Document` and returns the
        validated object or raises :class:`InputError`.
    """

    name: str
    detect: Callable[[Mapping[str, Any]], bool]
    check: str

    def run(self, doc: Document) -> Any:
        module, _, func = self.check.partition(":")
        return getattr(importlib.import_module(module), func)(doc)


#: The kinds, in the order in which detection tries them.
KINDS: dict[str, Kind] = {}


def register_kind(kind: Kind) -> None:
    """Add a kind of input file (done once, below, for every kind vbi knows)."""
    KINDS[kind.name] = kind


def detect_kind(data: Any) -> str | None:
    """The kind of a file from its top-level keys, or None."""
    if not isinstance(data, Mapping):
        return None
    for kind in KINDS.values():
        if kind.detect(data):
            return kind.name
    return None


register_kind(
    Kind(
        "study",
        lambda d: "base" in d and ("sweep" in d or "random" in d),
        "vbi.batch:check_document",
    )
)
register_kind(
    Kind("traffic", lambda d: "lanes" in d and "fleet" in d, "vbi.traffic.study:check_document")
)
register_kind(
    Kind("case", lambda d: "bridge" in d and "vehicles" in d, "vbi.checks:check_case_document")
)


def _is_bridge(data: Mapping[str, Any]) -> bool:
    """A beam (``spans``) or a document of another registered bridge kind (``kind: modal``);
    the registry is named by string, as the checks are, so the kinds of bridge stay in
    :mod:`vbi.input.bridge_kinds` alone."""
    if "spans" in data:
        return True
    kinds = importlib.import_module("vbi.input.bridge_kinds").BRIDGE_KINDS
    return isinstance(data.get("kind"), str) and data["kind"] in kinds


register_kind(Kind("bridge", _is_bridge, "vbi.checks:check_bridge_document"))
register_kind(
    Kind("vehicle", lambda d: "kind" in d or "tractor" in d, "vbi.checks:check_vehicle_document")
)
register_kind(
    Kind(
        "profile",
        lambda d: bool({"profile", "components", "left", "right"} & set(d)),
        "vbi.checks:check_profile_document",
    )
)
