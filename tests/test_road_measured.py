"""Measured profiles from CSV files: round trip, units, coverage, and clear errors."""

from __future__ import annotations

import numpy as np
import pytest

from vbi.cli import main
from vbi.config import parse_yaml, read_yaml
from vbi.errors import InputError
from vbi.input import road_spec_from
from vbi.input.road import check_document
from vbi.road import RoadExtent, build_road, read_profile_csv


def write(path, text):
    path.write_text(text, encoding="utf-8")
    return path


def table(x, z, sep):
    return "".join(f"{float(a)!r}{sep}{float(b)!r}\n" for a, b in zip(x, z, strict=True))


def file_road(tmp_path, csv_name, extent, extra=""):
    spec = road_spec_from(parse_yaml(f"profile: file\npath: {csv_name}\n{extra}"))
    return build_road(spec, extent, base_dir=tmp_path)


def test_round_trip_through_vbi_profile_csv(tmp_path):
    """A two-track road written by ``vbi profile --csv`` and read back as a file profile
    reproduces the elevations at the samples (12 significant digits are written) and, between
    them, the cubic spline through the samples."""
    definition = write(
        tmp_path / "pair.yaml",
        "profile: iso8608\nclass: C\nseed: 4\ncoherence: {separation: 1.8}\n",
    )
    out = tmp_path / "pair.csv"
    assert main(["profile", str(definition), "--length", "60", "--dx", "0.05",
                 "--csv", str(out)]) == 0  # fmt: skip
    original = build_road(road_spec_from(read_yaml(definition)), RoadExtent(0, 60, 0, 60, 2))
    measured = file_road(tmp_path, "pair.csv", RoadExtent(0, 60, 0, 60, 2))
    x = np.arange(0, 60.0 + 1e-9, 0.05)
    for k in (0, 1):
        assert np.allclose(measured.elevation(x, k), original.elevation(x, k), rtol=1e-11,
                           atol=1e-15)  # fmt: skip
    mid = x[:-1] + 0.025
    # between samples: the spline through 0.05 m samples of a spectrum reaching 4 cycle/m
    # differs from the original by ≲ (2π·4·0.05)⁴/384 of the shortest waves' amplitude
    assert np.max(np.abs(measured.elevation(mid) - original.elevation(mid))) < 2e-4
    assert np.max(np.abs(measured.elevation(mid) - original.elevation(mid))) > 0


def test_units_from_header_or_keys_and_x_offset(tmp_path):
    x = np.linspace(0, 10, 21)
    z = 0.01 * np.sin(x)
    write(tmp_path / "m.csv", "x [m], z [m]\n" + table(x, z, ", "))
    write(tmp_path / "mm.csv", "x (cm); z (mm)\n" + table(100 * x, 1000 * z, "; "))
    write(tmp_path / "bare.csv", "x\tz\n" + table(x, 1000 * z, "\t"))
    ext = RoadExtent(0, 10, 0, 10)
    ref = file_road(tmp_path, "m.csv", ext)
    mm = file_road(tmp_path, "mm.csv", ext)
    bare = file_road(tmp_path, "bare.csv", ext, "x_unit: m\nelevation_unit: mm\n")
    grid = np.linspace(0, 10, 333)
    assert np.allclose(mm.elevation(grid), ref.elevation(grid), rtol=1e-12, atol=1e-16)
    assert np.allclose(bare.elevation(grid), ref.elevation(grid), rtol=1e-12, atol=1e-16)
    shifted = file_road(tmp_path, "m.csv", RoadExtent(-5, 5, 0, 5), "x_offset: -5\n")
    assert np.allclose(shifted.elevation(grid - 5), ref.elevation(grid), rtol=1e-14, atol=1e-17)
    assert ref.slope(5.0) == pytest.approx(0.01 * np.cos(5.0), rel=2e-3)  # spline of sin


def test_two_tracks_by_name_and_single_track_use(tmp_path):
    write(tmp_path / "lr.csv", "x [m], right [mm], left [mm]\n"
          + "".join(f"{i}, {i}, {-i}\n" for i in range(6)))  # fmt: skip
    two = file_road(tmp_path, "lr.csv", RoadExtent(0, 5, 0, 5, 2))
    assert two.elevation(2.0, 0) == pytest.approx(-0.002)  # the 'left' column
    assert two.elevation(2.0, 1) == pytest.approx(0.002)
    planar = file_road(tmp_path, "lr.csv", RoadExtent(0, 5, 0, 5, 1))
    assert planar.elevation(3.0) == pytest.approx(-0.003)


def problems(path, **keys):
    with pytest.raises(InputError) as info:
        read_profile_csv(path, **keys)
    return [str(p) for p in info.value.problems]


BAD_FILES = {
    "unsorted": ("x [m], z [mm]\n0, 1\n1, 2\n0.5, 3\n2, 4\n3, 5\n",
                 "x = 0.5 m is less than x = 1 m on line 3; x must increase (line 4)"),
    "duplicate": ("# c\nx [m], z [mm]\n0, 1\n1, 2\n1, 3\n2, 4\n",
                  "x = 1 m repeats line 4; x must increase strictly (line 5)"),
    "nan": ("x [m], z [mm]\n0, 1\n1, nan\n2, 3\n3, 4\n",
            "nan in column 'z': values must be finite numbers (line 3)"),
    "text": ("x [m], z [mm]\n0, 1\n1, abc\n2, 3\n3, 4\n",
             "'abc' in column 'z' is not a number (line 3)"),
    "empty cell": ("x [m], z [mm]\n0, 1\n1, \n2, 3\n3, 4\n", "empty value in column 'z' (line 3)"),
    "too short": ("x [m], z [mm]\n0, 1\n1, 2\n", "too short: 2 data rows, at least 4 needed"),
    "four columns": ("x [m], a [mm], b [mm], c [mm]\n0, 1, 2, 3\n",
                     "expected 2 or 3 columns (x and one or two elevations: left, right), got 4"),
    "short row": ("x [m], left [mm], right [mm]\n0, 1, 2\n1, 2\n2, 3, 4\n3, 4, 5\n",
                  "2 values, expected 3 (x, left, right) (line 3)"),
    "no header": ("0, 1\n1, 2\n2, 3\n3, 4\n", "expected a header naming the columns"),
    "no unit": ("x, z [mm]\n0, 1\n1, 2\n2, 3\n3, 4\n",
                "the unit of column 'x' is not stated: write it in the header ('x [m]') or set "
                "x_unit (line 1)"),
    "bad unit": ("x [m], z [inch]\n0, 1\n1, 2\n2, 3\n3, 4\n", "unknown unit 'inch' of column 'z'"),
    "empty": ("# nothing\n\n", "empty profile file"),
}  # fmt: skip


@pytest.mark.parametrize("case", list(BAD_FILES))
def test_bad_files_give_errors_with_file_and_line(tmp_path, case):
    text, expected = BAD_FILES[case]
    path = write(tmp_path / "bad.csv", text)
    found = problems(path)
    assert found[0].startswith(str(path) + ": ")
    assert any(expected in p for p in found), found


def test_header_and_key_units_must_agree(tmp_path):
    path = write(tmp_path / "u.csv", "x [m], z [mm]\n0, 1\n1, 2\n2, 3\n3, 4\n")
    (msg,) = problems(path, elevation_unit="m")
    assert "column 'z' is in mm by its header but elevation_unit says m (line 1)" in msg


def test_many_bad_rows_are_all_listed(tmp_path):
    path = write(tmp_path / "b.csv", "x [m], z [mm]\n0, 1\n1, x\n2, y\n3, 4\n4, 5\n")
    found = problems(path)
    assert len(found) == 2 and "(line 3)" in found[0] and "(line 4)" in found[1]


def test_coverage_and_missing_file(tmp_path):
    write(tmp_path / "short.csv", "x [m], z [mm]\n0, 1\n1, 2\n2, 3\n3, 4\n")
    with pytest.raises(InputError, match=r"covers x = \[0, 3\] m .* needs \[-1, 3\] m"):
        file_road(tmp_path, "short.csv", RoadExtent(-1, 3, 0, 3))
    with pytest.raises(InputError, match="plus half the envelope window"):
        file_road(tmp_path, "short.csv", RoadExtent(0, 3, 0, 3), "envelope: {window: 0.2}\n")
    doc = parse_yaml("profile: file\npath: nowhere.csv\n", str(tmp_path / "p.yaml"))
    doc = type(doc)(doc.data, doc.source, tmp_path / "p.yaml", doc.lines)
    with pytest.raises(InputError) as info:
        check_document(doc)
    (msg,) = [str(p) for p in info.value.problems]
    assert msg.startswith(f"{tmp_path / 'p.yaml'}: path: no such file: ") and "(line 2)" in msg
