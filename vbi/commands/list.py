"""``vbi list bridges|vehicles|cases``: the libraries of ready inputs, one line each."""

from __future__ import annotations

import argparse
import re

#: What the user types -> the library's kind (vbi.config.library).
LIBRARIES = {"bridges": "bridge", "vehicles": "vehicle", "cases": "case"}
#: Longest description printed, in characters.
WIDTH = 96


def register(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "list",
        help="the library of bridges, vehicles or example cases, with a line on each",
        description="List the names a case may use (bridge: NAME, model: NAME) with the first "
        "line of each file's description; 'cases' are the example cases of a checkout.",
    )
    p.add_argument("what", choices=tuple(LIBRARIES), metavar="bridges|vehicles|cases")
    p.add_argument("--json", action="store_true", help="print {name: description} as JSON")
    p.set_defaults(func=run)


def one_line(text: str, width: int = WIDTH) -> str:
    """The first sentence of ``text`` on one line, cut at a clause boundary within ``width``."""
    text = " ".join(str(text).split())
    sentence = re.split(r"(?<=[a-z0-9)])\. (?=[A-Z])", text, maxsplit=1)[0].rstrip(".")
    if len(sentence) <= width:
        return sentence
    head = sentence[:width]
    for sep in ("; ", ": ", ", ", " ("):
        cut = head.rfind(sep)
        if cut > width // 3:
            return head[:cut]
    return head[: head.rfind(" ")] + " ..."


def entries(what: str) -> dict[str, str]:
    """{name: one-line description} of the library ``what`` ("bridges", ...), sorted."""
    from vbi.config import library_dir, library_names, read_yaml
    from vbi.errors import InputError

    kind = LIBRARIES[what]
    directory = library_dir(kind)
    out: dict[str, str] = {}
    for name in library_names(kind):
        try:
            data = read_yaml(directory / f"{name}.yaml").data
        except InputError as exc:
            out[name] = f"(unreadable: {exc.problems[0].message})"
            continue
        description = data.get("description") if isinstance(data, dict) else None
        out[name] = one_line(description) if description else ""
    return out


def run(args: argparse.Namespace) -> int:
    from vbi.commands._common import print_json
    from vbi.config import library_dir
    from vbi.errors import InputError, Problem

    if library_dir(LIBRARIES[args.what]) is None:
        raise InputError(
            Problem(
                "vbi list",
                (),
                f"no {args.what} library in this installation (the example cases ship with "
                "the source tree, not the wheel)",
            )
        )
    found = entries(args.what)
    if args.json:
        print_json(found)
        return 0
    width = max((len(n) for n in found), default=0)
    for name, description in found.items():
        print(f"{name.ljust(width)}  {description}".rstrip())
    return 0
