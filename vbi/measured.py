"""Measured road profiles from CSV files.

Format: optional comment lines starting with ``#``, a header line naming the columns, then one
row per point::

    # survey of 2024-05-02, lane 1
    x [m], left [mm], right [mm]
    0.00, 0.12, -0.40
    0.05, 0.18, -0.35

- 2 columns (x and one elevation) give one track, 3 columns give two tracks: the left and the
  right one (taken by the names ``left``/``right`` when the header uses them, else in order).
- Units go in the header, in brackets or parentheses (``x [m]``, ``z (mm)``), or in the spec
  keys ``x_unit`` / ``elevation_unit``; one of the two is required, and they must agree.
  Units: m, cm, mm, um (µm), km.
- Separators: comma, semicolon, tab or spaces (whichever the header uses).
- x must increase strictly (no duplicates); values must be finite numbers; at least 4 rows.

Errors name the file and the line:
``road.csv: x = 3.2 m repeats line 6; x must increase strictly (line 7)``.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from vbi.errors import InputError, Problem
from vbi.limits import read_input_text

__all__ = ["LENGTH_UNITS", "MIN_ROWS", "MeasuredProfile", "read_profile_csv", "resolve_path"]

#: Length units accepted in headers and keys, in metres.
LENGTH_UNITS: dict[str, float] = {
    "m": 1.0,
    "cm": 1e-2,
    "mm": 1e-3,
    "um": 1e-6,
    "µm": 1e-6,
    "km": 1e3,
}

#: Fewest data rows a profile file may have.
MIN_ROWS = 4

#: At most this many problems are listed for one file.
_MAX_PROBLEMS = 20

_HEADER_CELL = re.compile(r"^\s*(?P<name>.*?)\s*(?:[\[(]\s*(?P<unit>[^\])]*?)\s*[\])])?\s*$")


@dataclass(frozen=True)
class MeasuredProfile:
    """A profile read from a file, in SI units.

    Attributes
    ----------
    source : str
        The file, for messages.
    x : ndarray
        Strictly increasing positions (m), as in the file (before any ``x_offset``).
    tracks : tuple of ndarray
        Elevations (m, positive up): one track, or the left and right tracks.
    """

    source: str
    x: np.ndarray
    tracks: tuple[np.ndarray, ...]


def read_profile_csv(
    path: str | Path,
    x_unit: str | None = None,
    elevation_unit: str | None = None,
) -> MeasuredProfile:
    """Read and check a profile CSV file (format in the module docstring).

    Parameters
    ----------
    path : str or Path
        The file.
    x_unit, elevation_unit : str, optional
        Units of the x and elevation columns when the header does not state them.

    Returns
    -------
    MeasuredProfile

    Raises
    ------
    InputError
        Missing file, bad header, bad values (with their lines), unsorted or repeated x, too
        few rows.
    """
    source = str(path)
    text = read_input_text(path, "profile file", "utf-8-sig")
    lines = [
        (i + 1, line)
        for i, line in enumerate(text.splitlines())
        if line.strip() and not line.lstrip().startswith("#")
    ]
    if not lines:
        raise InputError(Problem(source, (), "empty profile file: expected a header and rows"))
    header_line, header = lines[0]
    split = _splitter(header)
    names, scales = _columns(source, header_line, split(header), x_unit, elevation_unit)
    x, z = _rows(source, lines[1:], split, names, scales)
    _check_x(source, x, [n for n, _ in lines[1:]])
    order = _track_order(names)
    return MeasuredProfile(source, x, tuple(z[:, k] for k in order))


def _splitter(header: str):
    for sep in (",", ";", "\t"):
        if sep in header:
            return lambda line, sep=sep: [c.strip() for c in line.split(sep)]
    return lambda line: line.split()


def _columns(source, line, cells, x_unit, elevation_unit):
    def fail(message: str) -> InputError:
        return InputError(Problem(source, (), message, line))

    if len(cells) not in (2, 3):
        raise fail(
            f"expected 2 or 3 columns (x and one or two elevations: left, right), got "
            f"{len(cells)}: {', '.join(repr(c) for c in cells)}"
        )
    names, scales = [], []
    for k, cell in enumerate(cells):
        match = _HEADER_CELL.match(cell)
        name = match.group("name") if match else cell
        unit = match.group("unit") if match else None
        if not name or _is_number(name):
            raise fail(f"expected a header naming the columns (e.g. 'x [m], z [mm]'), got {cell!r}")
        key, key_name = (x_unit, "x_unit") if k == 0 else (elevation_unit, "elevation_unit")
        scales.append(_scale(fail, name, unit, key, key_name))
        names.append(name)
    return names, scales


def _scale(fail, name, unit, key, key_name) -> float:
    known = ", ".join(u for u in LENGTH_UNITS if u != "µm")
    if unit is not None and unit not in LENGTH_UNITS:
        raise fail(f"unknown unit {unit!r} of column {name!r}; expected one of: {known}")
    if unit is None and key is None:
        raise fail(
            f"the unit of column {name!r} is not stated: write it in the header "
            f"('{name} [m]') or set {key_name}"
        )
    if unit is not None and key is not None and LENGTH_UNITS[unit] != LENGTH_UNITS[key]:
        raise fail(f"column {name!r} is in {unit} by its header but {key_name} says {key}")
    return LENGTH_UNITS[unit if unit is not None else key]


def _is_number(text: str) -> bool:
    try:
        float(text)
    except ValueError:
        return False
    return True


def _rows(source, rows, split, names, scales):
    problems: list[Problem] = []
    values = np.empty((len(rows), len(names)))
    for i, (line, text) in enumerate(rows):
        cells = split(text)
        if len(cells) != len(names):
            problems.append(
                Problem(
                    source,
                    (),
                    f"{len(cells)} values, expected {len(names)} ({', '.join(names)})",
                    line,
                )
            )
            continue
        for k, cell in enumerate(cells):
            message = _bad_value(cell, names[k])
            if not message:
                values[i, k] = float(cell) * scales[k]
                message = _beyond(values[i, k], names[k], k == 0)
            if message:
                problems.append(Problem(source, (), message, line))
        if len(problems) >= _MAX_PROBLEMS:
            break
    if problems:
        raise InputError(problems)
    if len(rows) < MIN_ROWS:
        raise InputError(
            Problem(source, (), f"too short: {len(rows)} data rows, at least {MIN_ROWS} needed")
        )
    return values[:, 0], values[:, 1:]


#: Largest |x| (m) and |elevation| (m) a profile file may hold: 10 000 km of road, 10 km of
#: height (absolute elevations included); beyond them slopes and splines lose every digit.
MAX_X = 1e7
MAX_ELEVATION = 1e4


def _beyond(value: float, name: str, is_x: bool) -> str | None:
    limit = MAX_X if is_x else MAX_ELEVATION
    if abs(value) <= limit:
        return None
    what = "x" if is_x else "elevation"
    return f"{value:g} m in column {name!r}: {what} beyond ±{limit:g} m"


def _bad_value(cell: str, name: str) -> str | None:
    if not cell:
        return f"empty value in column {name!r}"
    try:
        value = float(cell)
    except ValueError:
        return f"{cell!r} in column {name!r} is not a number"
    if not math.isfinite(value):
        return f"{cell} in column {name!r}: values must be finite numbers"
    return None


def _check_x(source: str, x: np.ndarray, line_of: list[int]) -> None:
    problems = []
    for i in np.flatnonzero(np.diff(x) <= 0)[:_MAX_PROBLEMS]:
        a, b = line_of[i], line_of[i + 1]
        if x[i + 1] == x[i]:
            text = f"x = {x[i + 1]:g} m repeats line {a}; x must increase strictly"
        else:
            text = f"x = {x[i + 1]:g} m is less than x = {x[i]:g} m on line {a}; x must increase"
        problems.append(Problem(source, (), text, b))
    if problems:
        raise InputError(problems)


def _track_order(names: list[str]) -> list[int]:
    if len(names) == 3:
        lower = [n.strip().lower() for n in names[1:]]
        if lower == ["right", "left"]:
            return [1, 0]
    return list(range(len(names) - 1))


def resolve_path(path: str, base_dir: Path | None) -> Path:
    """``path`` as written in a spec, resolved against ``base_dir`` when relative."""
    p = Path(path).expanduser()
    if not p.is_absolute() and base_dir is not None:
        p = Path(base_dir) / p
    return p
