"""``vbi export FILE [--xdmf OUT.xdmf] [--vtu OUT.pvd] [--csv DIR]``: files for other tools."""

from __future__ import annotations

import argparse
from pathlib import Path

from vbi.errors import InputError, Problem, UsageError


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "export",
        help="export a results file for ParaView (XDMF, VTU) or spreadsheets (CSV)",
        description="Export a crossing's results file (HDF5 from vbi run). The bridge is a "
        "line mesh along x with the deflection (m, positive up) and the displacement "
        "vector (0, 0, w) as point data at every output time.",
    )
    p.add_argument("file", metavar="FILE", help="results file (HDF5)")
    p.add_argument(
        "--xdmf",
        metavar="OUT.xdmf",
        help="XDMF time series (its data goes to OUT.xdmf.h5 beside it)",
    )
    p.add_argument(
        "--vtu",
        metavar="OUT.pvd",
        help="one VTU file per output step in OUT_vtu/ and the collection OUT.pvd",
    )
    p.add_argument(
        "--csv",
        metavar="DIR",
        help="sensors.csv, wheels.csv and envelope.csv in DIR (header rows with units)",
    )
    p.add_argument(
        "--overwrite",
        action="store_true",
        help="replace existing files that are not exports vbi wrote",
    )
    p.set_defaults(func=run)


def _check_target(source: Path, target: str | None, flag: str, *also: Path) -> None:
    if target is None:
        return
    for path in (Path(target), *also):
        if path.resolve() == source.resolve():
            raise InputError(Problem(flag, (), f"{path} is the results file being exported"))


def run(args: argparse.Namespace) -> int:
    import contextlib

    from vbi.io import export
    from vbi.io.hdf5 import load_results
    from vbi.io.lock import output_lock

    if not (args.xdmf or args.vtu or args.csv):
        raise UsageError(Problem("vbi export", (), "nothing to do: give --xdmf, --vtu or --csv"))
    source = Path(args.file)
    if args.xdmf:
        _check_target(source, args.xdmf, "--xdmf", Path(args.xdmf + ".h5"))
    _check_target(source, args.vtu, "--vtu")
    if args.csv:
        _check_target(source, args.csv, "--csv", *(Path(args.csv) / n for n in export.CSV_FILES))
    targets = export.check_targets(args.xdmf, args.vtu, args.csv, args.overwrite)
    with contextlib.ExitStack() as locks:
        for _, target in targets:
            locks.enter_context(output_lock(target))
        return _export(args, source, load_results(source))


def _export(args: argparse.Namespace, source: Path, results) -> int:
    from vbi.io import export

    written: list[Path] = []
    try:
        for target in (args.xdmf, args.vtu):
            if target:
                Path(target).parent.mkdir(parents=True, exist_ok=True)
        if args.xdmf:
            written += export.write_xdmf(results, args.xdmf)
        if args.vtu:
            written.append(export.write_vtu(results, args.vtu)[0])
        if args.csv:
            written += export.write_csv(results, args.csv)
    except OSError as exc:
        from vbi.errors import RunError

        raise RunError(
            f"{exc.filename or 'vbi export'}: cannot write: {exc.strerror or exc}; "
            "existing files there are kept"
        ) from None
    for path in written:
        print(path)
    return 0
