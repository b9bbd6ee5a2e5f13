"""Small HDF5 helpers: labelled datasets with units, UTF-8 strings, JSON text.

Every dataset vbi writes carries a ``units`` attribute (UDUNITS spelling: ``m``, ``N m``,
``m/s^2``; ``1`` for dimensionless numbers, flags, counts and indices; empty for text) and,
where useful, ``description`` and ``positive`` (the sign convention). Strings are HDF5
variable-length UTF-8; nothing is pickled.

Corruption is detected, not read back: every non-empty numeric array is stored chunked with
HDF5's Fletcher-32 checksum filter (a damaged chunk fails to read), and every string dataset
carries a ``sha256`` attribute of its text (HDF5 cannot filter variable-length data), checked
by :func:`read_strings`. :func:`read_checked` turns either failure into one
:class:`vbi.errors.InputError`.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import math
from collections.abc import Iterator, Sequence
from typing import Any

import h5py
import numpy as np

__all__ = [
    "COMPRESS_ABOVE",
    "CorruptData",
    "dataset",
    "from_json",
    "read_checked",
    "read_strings",
    "string_dataset",
    "to_json",
]

#: Arrays with more elements than this are stored chunked, shuffled and gzip-compressed
#: (gzip is in every HDF5 build, so any tool can still read them).
COMPRESS_ABOVE = 1 << 16


class CorruptData(ValueError):
    """A dataset whose stored checksum does not match its content."""


def dataset(
    group: h5py.Group,
    name: str,
    data: Any,
    units: str,
    *,
    dims: Sequence[h5py.Dataset | None] = (),
    description: str | None = None,
    positive: str | None = None,
    dtype: Any = None,
) -> h5py.Dataset:
    """Create ``group[name]`` from ``data`` with its attributes and dimension scales.

    Parameters
    ----------
    units : str
        The ``units`` attribute.
    dims : sequence of h5py.Dataset or None
        A dimension scale to attach along each axis (None: none on that axis).
    description, positive : str, optional
        Stored as attributes of the same names when given.
    dtype : numpy dtype, optional
        Storage type (default: that of ``data``).
    """
    array = np.asarray(data, dtype=dtype)
    options: dict[str, Any] = {}
    if array.size and array.ndim:  # a checksum per chunk (scalars and empty arrays: none)
        options = {"chunks": True, "fletcher32": True}
    if array.size > COMPRESS_ABOVE:
        options.update(compression="gzip", compression_opts=4, shuffle=True)
    ds = group.create_dataset(name, data=array, **options)
    _attributes(ds, units, description, positive)
    for axis, scale in enumerate(dims):
        if scale is not None:
            ds.dims[axis].attach_scale(scale)
            ds.dims[axis].label = _scale_name(scale)
    return ds


def string_dataset(
    group: h5py.Group,
    name: str,
    values: str | Sequence[str],
    *,
    description: str | None = None,
    scale: str | None = None,
) -> h5py.Dataset:
    """A UTF-8 variable-length string dataset (scalar for a str), ``units = ""``.

    ``scale``, when given, makes it a dimension scale of that name (labels of an axis).
    """
    kind = h5py.string_dtype("utf-8")
    if isinstance(values, str):
        ds = group.create_dataset(name, data=values, dtype=kind)
    else:
        values = list(values)
        ds = group.create_dataset(name, data=np.array(values, dtype=object), dtype=kind)
    _attributes(ds, "", description, None)
    ds.attrs["sha256"] = _text_digest(values)
    if scale is not None:
        ds.make_scale(scale)
    return ds


def _text_digest(values: str | Sequence[str]) -> str:
    """SHA-256 (hex) of a string dataset's text: the str, or the strings joined by NUL."""
    text = values if isinstance(values, str) else "\x00".join(values)
    return hashlib.sha256(text.encode("utf-8", "surrogatepass")).hexdigest()


def read_strings(ds: h5py.Dataset) -> str | tuple[str, ...]:
    """A string dataset as a str (scalar) or a tuple of str.

    Raises
    ------
    CorruptData
        If the dataset has a ``sha256`` attribute (vbi writes one) that its text does not
        match.
    """
    try:
        out = ds.asstr()[()] if ds.shape == () else tuple(ds.asstr()[()].tolist())
    except UnicodeDecodeError as exc:
        raise CorruptData(f"{ds.name}: not UTF-8 text ({exc})") from None
    stored = ds.attrs.get("sha256")
    if stored is not None:
        stored = stored.decode() if isinstance(stored, bytes) else str(stored)
        if stored != _text_digest(out):
            raise CorruptData(f"{ds.name}: its text does not match its checksum")
    return out


@contextlib.contextmanager
def read_checked(path: Any) -> Iterator[None]:
    """Turn a checksum failure (or an unreadable chunk) while reading ``path`` into one
    :class:`~vbi.errors.InputError`: the file is damaged."""
    from vbi.errors import InputError, Problem

    try:
        yield
    except CorruptData as exc:
        raise InputError(
            Problem(str(path), (), f"damaged file: {exc}; restore it or compute it again")
        ) from None
    except OSError as exc:  # HDF5: a checksum, a filter or an address that fails
        reason = str(exc).splitlines()[0].strip() if str(exc) else type(exc).__name__
        raise InputError(
            Problem(
                str(path),
                (),
                f"damaged file: cannot read its data ({reason}); restore it or compute it again",
            )
        ) from None


def _attributes(ds: h5py.Dataset, units: str, description: str | None, positive: str | None):
    ds.attrs["units"] = units
    if description is not None:
        ds.attrs["description"] = description
    if positive is not None:
        ds.attrs["positive"] = positive


def _scale_name(scale: h5py.Dataset) -> str:
    name = scale.attrs.get("NAME", b"")
    return name.decode() if isinstance(name, bytes) else str(name)


def _plain(obj: Any) -> Any:
    """Numpy scalars and arrays to plain Python; NaN and ±inf to None (as ``--json``)."""
    if isinstance(obj, dict):
        return {str(k): _plain(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_plain(v) for v in obj]
    if isinstance(obj, np.ndarray):
        return _plain(obj.tolist())
    if isinstance(obj, np.bool_):
        return bool(obj)
    if isinstance(obj, np.integer):
        return int(obj)
    if isinstance(obj, float | np.floating):
        value = float(obj)
        return value if math.isfinite(value) else None
    return obj


def to_json(obj: Any) -> str:
    """JSON text of plain data (numpy values converted, non-finite numbers as null)."""
    return json.dumps(_plain(obj), sort_keys=False)


def from_json(text: str) -> Any:
    """Inverse of :func:`to_json` (non-finite numbers come back as None)."""
    return json.loads(text)


def stamp(attrs: h5py.AttributeManager, kind: str, fmt: str, version: int) -> None:
    """The root attributes every vbi file carries: kind, format and its version, the vbi
    version that wrote it and when (UTC, ISO 8601)."""
    import datetime as _dt

    from vbi import __version__

    attrs["kind"] = kind
    attrs["format"] = fmt
    attrs["format_version"] = version
    attrs["vbi_version"] = __version__
    attrs["created"] = _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds")
