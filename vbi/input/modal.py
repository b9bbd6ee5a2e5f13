"""Modal bridge input (``kind: modal``): a bridge in modal coordinates.

Two sources of modes (see ``docs/modal.md``)::

    # vbi's own bridge reduced to its lowest modes
    bridge: {kind: modal, of: ss-25m, modes: 20}          # or max_frequency: 60 (Hz)
    bridge: {kind: modal, of: {spans: [25.0], ...}, modes: 10, damping: {ratio: 0.02}}

    # modes from any finite-element program, in a mode file (XDMF, VTU: meshio)
    name: two-girder-deck
    kind: modal
    file: two-girder-deck-modes.vtu                       # relative to this file
    frequencies_hz: [3.91, 5.02, ...]                     # one per mode in the file, ascending
    modal_masses: [1.0, ...]                              # kg; default 1 (mass-normalised)
    damping: {ratio: 0.02}                                # or a list, one ratio per mode
    lane: 1.75                                            # m: y of the vehicle's centre line
    axis: {origin: [0.0, 0.0], direction: [1.0, 0.0]}     # optional: the file's bridge axis

``of`` is a library name, a path (relative to the referring file) or an inline bridge, as any
bridge reference; :func:`modal_spec_from` resolves it into the parent's validated spec before
validation. ``modes`` equal to the parent's number of DOFs keeps every mode. Damping is by
default the parent's projected on the modes (ζ_i = α/2ω_i + βω_i/2 for Rayleigh damping); a
mode file has no parent, so its damping is given here (``ratio``, default 0).
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Literal

from pydantic import field_validator, model_validator

from vbi.errors import InputError
from vbi.limits import check_input_file, path_problem
from vbi.spec import Finite, Positive, PositiveInt, Spec, bad

__all__ = ["Axis", "ModalDamping", "ModalSpec", "modal_spec_from"]


class ModalDamping(Spec):
    """Modal damping ratios ζ >= 0 (fractions of critical): one for every mode, or a list of
    one per mode (ζ >= 1, overdamped, occurs for high modes under Rayleigh damping)."""

    ratio: Any

    @field_validator("ratio", mode="plain")
    @classmethod
    def _ratios(cls, value: Any) -> float | tuple[float, ...]:
        def number(v: Any, where: str) -> float:
            if isinstance(v, bool) or not isinstance(v, int | float) or not math.isfinite(v):
                raise bad("{where}expected a finite number, got {v!r}", where=where, v=v)
            if v < 0:
                raise bad("{where}must be >= 0 (fraction of critical), got {v}", where=where, v=v)
            return float(v)

        if isinstance(value, list | tuple):
            if not value:
                raise bad("expected a ratio or a list of one ratio per mode, got an empty list")
            return tuple(number(v, f"entry {i}: ") for i, v in enumerate(value))
        return number(value, "")


class Axis(Spec):
    """The bridge's longitudinal axis in a mode file's coordinates (m): x along ``direction``
    from the deck's first point, y to its left, measured from ``origin``."""

    origin: tuple[Finite("m"), Finite("m")] = (0.0, 0.0)
    direction: tuple[Finite(""), Finite("")] = (1.0, 0.0)

    @field_validator("direction")
    @classmethod
    def _nonzero(cls, value):
        if value[0] == 0 and value[1] == 0:
            raise bad("expected a non-zero direction (dx, dy), got (0, 0)")
        return value


class ModalSpec(Spec):
    """A bridge described by its modes (modal mass 1, K = diag ω², C = diag 2ζω).

    Attributes
    ----------
    of : bridge spec or None
        The parent bridge (a validated spec of another kind) whose modes are kept.
    file : str or None
        Absolute path of a mode file (resolved from the document's directory).
    modes : int or None
        Number of lowest modes kept (default: all of a file; required with ``of`` unless
        ``max_frequency`` is given).
    max_frequency : float or None
        Keep the modes up to this frequency (Hz).
    frequencies_hz : tuple of float
        Natural frequencies (Hz) of the modes of ``file``, ascending.
    modal_masses : tuple of float or None
        Modal masses (kg) of the shapes of ``file`` (default: mass-normalised shapes).
    damping : ModalDamping or None
        Modal damping ratios; None: the parent's (``of``) or undamped (``file``).
    lane : float
        Lateral position (m, positive left) of the vehicles' centre line on a mode file's
        deck: a wheel at lateral offset y runs at ``lane + y``.
    axis : Axis or None
        The longitudinal axis in the file's coordinates (default: the file's x axis, y = 0).
    """

    kind: Literal["modal"]
    name: str | None = None
    description: str = ""
    of: Any = None
    file: str | None = None
    modes: PositiveInt | None = None
    max_frequency: Positive("Hz") | None = None
    frequencies_hz: tuple[Positive("Hz"), ...] | None = None
    modal_masses: tuple[Positive("kg"), ...] | None = None
    damping: ModalDamping | None = None
    lane: Finite("m") = 0.0
    axis: Axis | None = None

    @field_validator("of", mode="plain")
    @classmethod
    def _parent(cls, value: Any) -> Any:
        if value is not None and not hasattr(value, "kind"):
            raise bad("expected a bridge: a library name, a path or an inline bridge mapping")
        if getattr(value, "kind", None) == "modal":
            raise bad("a modal bridge reduces a bridge of another kind, not a modal one")
        return value

    @field_validator("frequencies_hz")
    @classmethod
    def _ascending(cls, value):
        if value is not None:
            for i in range(1, len(value)):
                if not value[i] >= value[i - 1]:
                    raise bad(
                        "frequencies must be ascending (Hz): entry {i} ({f}) is below entry "
                        "{j} ({g})",
                        i=i,
                        f=value[i],
                        j=i - 1,
                        g=value[i - 1],
                    )
        return value

    @model_validator(mode="after")
    def _one_source(self):
        if (self.of is None) == (self.file is None):
            raise bad("give exactly one of 'of' (a bridge to reduce) and 'file' (a mode file)")
        if self.modes is not None and self.max_frequency is not None:
            raise bad("give either modes or max_frequency (Hz), not both")
        if self.of is not None:
            if self.modes is None and self.max_frequency is None:
                raise bad("give modes (how many to keep) or max_frequency (Hz)")
            for key in ("frequencies_hz", "modal_masses"):
                if getattr(self, key) is not None:
                    raise bad(
                        "{key} belongs to a mode file; the modes of 'of' are computed", key=key
                    )
        else:
            if self.frequencies_hz is None:
                raise bad("a mode file needs frequencies_hz: one natural frequency (Hz) per mode")
            n = len(self.frequencies_hz)
            if self.modal_masses is not None and len(self.modal_masses) != n:
                raise bad(
                    "expected one modal mass (kg) per frequency: {n}, got {m}",
                    n=n,
                    m=len(self.modal_masses),
                )
        ratio = None if self.damping is None else self.damping.ratio
        if isinstance(ratio, tuple) and self.frequencies_hz is not None:
            if len(ratio) != len(self.frequencies_hz):
                raise bad(
                    "damping.ratio: expected one ratio per mode ({n}), got {m}",
                    n=len(self.frequencies_hz),
                    m=len(ratio),
                )
        return self


def modal_spec_from(doc, bridge_reference) -> ModalSpec:
    """Validate a ``kind: modal`` document, resolving ``of`` and ``file`` first.

    Parameters
    ----------
    doc : Document
        The modal bridge's mapping.
    bridge_reference : callable
        ``bridge_reference(doc, key) -> spec``: the bridge that ``doc``'s ``key`` names (a
        library name, a path relative to the document, or an inline mapping), validated
        (:func:`vbi.input.bridge_files.bridge_reference`).

    Raises
    ------
    InputError
        At the key path of the problem (``of``, ``file`` or a key of the modal spec).
    """
    from vbi.config import Document, validate

    data = dict(doc.data)
    if isinstance(data.get("of"), str | dict):
        data["of"] = bridge_reference(doc, "of")
    file = data.get("file")
    if isinstance(file, str):
        path = Path(file).expanduser()
        path = path if path.is_absolute() else doc.base_dir / path
        bad_name = path_problem(path)
        if bad_name is not None:
            raise doc.error(("file",), f"not a file name: {bad_name}")
        if not path.exists():
            raise doc.error(("file",), f"mode file not found: {path}")
        try:
            check_input_file(path, "mode file")
        except InputError as exc:
            raise doc.error(("file",), exc.problems[0].message) from None
        data["file"] = str(path.resolve())
    sub = Document(data, doc.source, doc.path, doc.lines, doc.prefix, doc.overridden)
    return validate(ModalSpec, sub)
