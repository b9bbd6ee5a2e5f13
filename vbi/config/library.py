"""Libraries of ready inputs (bridges, vehicles) and references to them by name or path."""

from __future__ import annotations

import difflib
import os
from pathlib import Path

from vbi.config.documents import Document, KeyPath, read_yaml
from vbi.errors import InputError, Problem, excerpt
from vbi.limits import path_problem

__all__ = ["library_dir", "library_names", "load_document", "resolve_reference"]

_PACKAGE_DIR = Path(__file__).resolve().parent.parent

#: Where each library lives: (directory inside the installed package, directory in a checkout).
_LIBRARIES: dict[str, tuple[Path, ...]] = {
    "bridge": (_PACKAGE_DIR / "data" / "bridges", _PACKAGE_DIR.parent / "bridges"),
    "vehicle": (_PACKAGE_DIR / "vehicle" / "library",),
    "case": (_PACKAGE_DIR.parent / "cases",),  # the example cases of a checkout or sdist
}


def library_dir(kind: str) -> Path | None:
    """The directory holding the library of ``kind`` ("bridge", "vehicle", "case"), or None."""
    for candidate in _LIBRARIES.get(kind, ()):
        if candidate.is_dir():
            return candidate
    return None


def library_names(kind: str) -> list[str]:
    """Names available in the library of ``kind``, sorted."""
    directory = library_dir(kind)
    if directory is None:
        return []
    return sorted(p.stem for p in directory.glob("*.yaml"))


def _looks_like_path(ref: str) -> bool:
    return "/" in ref or os.sep in ref or ref.endswith((".yaml", ".yml"))


def resolve_reference(ref: str, kind: str, base_dir: Path | None = None) -> Path | None:
    """Resolve ``ref`` (a library name or a path) to a file; None if nothing matches.

    A path (anything with a separator or a ``.yaml``/``.yml`` suffix) is taken relative to
    ``base_dir`` first, then to the working directory. A bare name is looked up in the library
    of ``kind``, then as ``NAME.yaml`` beside ``base_dir``.
    """
    candidates: list[Path] = []
    if _looks_like_path(ref):
        p = Path(ref).expanduser()
        if not p.is_absolute() and base_dir is not None:
            candidates.append(base_dir / p)
        candidates.append(p)
    else:
        directory = library_dir(kind)
        if directory is not None:
            candidates.append(directory / f"{ref}.yaml")
        if base_dir is not None:
            candidates.append(base_dir / f"{ref}.yaml")
    for c in candidates:
        try:
            if c.is_file():
                return c
        except (OSError, ValueError):  # a name the file system refuses: not a match
            continue
    return None


def load_document(
    ref: str, kind: str, referrer: Document | None = None, at: KeyPath = ()
) -> Document:
    """Read the file that ``ref`` names (library name or path) as a :class:`Document`.

    ``referrer`` and ``at`` say where the reference was written, for the error if it cannot
    be resolved.
    """
    base = referrer.base_dir if referrer is not None else None
    problem = path_problem(ref) if isinstance(ref, str) else None
    if problem is not None:
        message = f"not a {kind} name nor a file name: {problem} ({excerpt(ref)})"
        if referrer is not None:
            raise referrer.error(at, message)
        raise InputError(Problem("<reference>", (), message))
    found = resolve_reference(ref, kind, base)
    if found is None and _looks_like_path(ref):
        where = (base / ref) if base is not None and not Path(ref).is_absolute() else Path(ref)
        message = f"{kind} file not found: {where}"
        if referrer is not None:
            raise referrer.error(at, message)
        raise InputError(Problem(ref, (), message))
    if found is None:
        names = library_names(kind)
        hint = ""
        close = difflib.get_close_matches(ref, names, n=1)
        if close:
            hint = f"; did you mean '{close[0]}'?"
        elif names:
            hint = f"; library {kind}s: {', '.join(names)}"
        message = f"no {kind} named {excerpt(ref)} (not a library name nor an existing file){hint}"
        if referrer is not None:
            raise referrer.error(at, message)
        raise InputError(Problem(ref, (), message))
    doc = read_yaml(found)
    _check_kind(doc, kind, referrer, at)
    return doc


def _check_kind(doc: Document, kind: str, referrer: Document | None, at: KeyPath) -> None:
    """Refuse a file of another recognised kind where a ``kind`` is expected (a bridge
    file named as a vehicle model)."""
    from vbi.config.kinds import detect_kind

    found = detect_kind(doc.data)
    if found is None or found == kind or kind not in ("bridge", "vehicle"):
        return
    message = f"{doc.source} is a {found} file, expected a {kind}"
    if referrer is not None:
        raise referrer.error(at, message)
    raise doc.error((), message)
