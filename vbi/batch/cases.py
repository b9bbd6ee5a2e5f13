"""Cases of a batch's runs, validated with their shared parts validated once.

The runs of a batch usually share bridge and vehicle (their data inlined by the parent) and
differ in speed, start and road. :class:`CaseBuilder` validates each run's case with
:func:`vbi.checks.case_from_document` (the same spec models, the same errors with key paths),
but resolves an inlined bridge or vehicle only the first time its data is seen, and
records the case text as JSON (which is YAML 1.2) instead of re-emitting YAML: for runs of a
few tens of milliseconds, the YAML emitter would otherwise cost more than the crossing.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from vbi.case import Case
from vbi.checks import case_from_document, checked_bridge_spec, checked_vehicle_spec
from vbi.config import Document

__all__ = ["CaseBuilder"]


class CaseBuilder:
    """Builds :class:`~vbi.case.Case` objects, sharing validated bridges and vehicles."""

    def __init__(self, record_text: bool = True) -> None:
        self._parts: dict[tuple[str, str], Any] = {}
        #: whether each case records its text (only a run that keeps its whole results
        #: writes it; a summary costs a JSON dump per run less without it)
        self.record_text = record_text

    def _part(self, kind: str, data: Any, doc: Document, at: tuple) -> Any:
        key = (kind, json.dumps(data, sort_keys=True))
        if key not in self._parts:
            build = checked_bridge_spec if kind == "bridge" else checked_vehicle_spec
            self._parts[key] = build(doc.sub(*at))
        return self._parts[key]

    def _bridge(self, doc: Document, ref: Any):
        if isinstance(ref, str):
            raise doc.error(("bridge",), "expected the bridge inline (a study run)")
        return self._part("bridge", ref, doc, ("bridge",))

    def _vehicle(self, doc: Document, i: int, ref: Any):
        at = ("vehicles", i, "model")
        if isinstance(ref, str):
            raise doc.error(at, "expected the model inline")
        return self._part("vehicle", ref, doc, at), "inline"

    def build(self, data: dict, source: str, path: str | None) -> Case:
        """The validated case of ``data`` (bridge and vehicle models inlined)."""
        doc = Document(data, source, Path(path) if path else None)
        return case_from_document(
            doc,
            bridge_spec=self._bridge,
            vehicle_spec=self._vehicle,
            text=json.dumps(data, indent=1) if self.record_text else "",
        )
