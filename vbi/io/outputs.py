"""Rules on where a command may write: never over its own inputs, never over a file that vbi
did not write unless told to, never outside a case's directory unless the command line says.

- :func:`case_output` resolves an output named *in a case file* (``output.file``): relative
  to the case's directory, and inside it (no absolute path, no ``..`` that leaves it, no
  symbolic link out of it). An output given on the command line may go anywhere.
- :func:`check_not_input` refuses an output that is one of the command's input files.
- :func:`check_replaceable` refuses to replace an existing file that is not a vbi file of the
  expected kind (an HDF5 file whose root ``format`` attribute vbi wrote) unless the user gave
  ``--overwrite``.
"""

from __future__ import annotations

import os
from collections.abc import Iterable
from pathlib import Path

from vbi.errors import InputError, Problem

__all__ = ["case_output", "check_not_input", "check_replaceable", "vbi_format"]


def case_output(case, file: str) -> Path:
    """The output ``file`` written in ``case`` (``output.file``), inside its directory.

    Raises
    ------
    InputError
        At ``output.file`` if the path is absolute or leaves the case's directory.
    """
    doc = case.document
    base = doc.base_dir
    p = Path(file).expanduser()
    if p.is_absolute():
        raise doc.error(
            ("output", "file"),
            f"an absolute path ({file}) is not allowed in a case file; give it on the "
            "command line (vbi run CASE -o PATH)",
        )
    target = base / p
    inside = base.resolve()
    resolved = target.parent.resolve() / target.name
    if resolved.is_symlink():
        resolved = resolved.resolve()
    if not resolved.is_relative_to(inside):
        raise doc.error(
            ("output", "file"),
            f"{file} leaves the case's directory ({base}); outputs named in a case stay "
            "beside it — give other places on the command line (vbi run CASE -o PATH)",
        )
    return target


def check_not_input(target: str | os.PathLike, inputs: Iterable[Path], flag: str) -> None:
    """Refuse ``target`` when it is one of ``inputs`` (resolved paths)."""
    resolved = Path(target).resolve()
    for p in inputs:
        if p == resolved:
            raise InputError(
                Problem(flag, (), f"{target} is an input of this command; refusing to overwrite it")
            )


def vbi_format(path: str | os.PathLike) -> str | None:
    """The ``format`` attribute (``vbi.results``, ``vbi.study``) of a vbi HDF5 file; None for
    any other file."""
    try:
        with open(path, "rb") as f:
            if f.read(8) != b"\x89HDF\r\n\x1a\n":
                return None
        import h5py

        with h5py.File(path, "r") as f:
            fmt = f.attrs.get("format")
    except (OSError, ValueError):
        return None
    if isinstance(fmt, bytes):
        fmt = fmt.decode(errors="replace")
    return fmt if isinstance(fmt, str) and fmt.startswith("vbi.") else None


def check_replaceable(
    target: str | os.PathLike, formats: tuple[str, ...], overwrite: bool, flag: str
) -> None:
    """Refuse to replace an existing ``target`` that is not a vbi file of one of ``formats``
    (``overwrite`` lifts the refusal; a directory is always refused).

    A damaged vbi file (one that no longer opens) counts as not a vbi file: replacing it needs
    ``--overwrite`` too.
    """
    p = Path(target)
    if not p.exists() and not p.is_symlink():
        return
    if p.is_dir():
        raise InputError(Problem(flag, (), f"{target} is a directory"))
    if overwrite:
        return
    found = vbi_format(p)
    if found in formats:
        return
    what = f"a {found} file" if found else "not a file vbi wrote (or a damaged one)"
    raise InputError(
        Problem(
            flag,
            (),
            f"{target} exists and is {what}; refusing to replace it (give --overwrite to "
            "replace it)",
        )
    )
