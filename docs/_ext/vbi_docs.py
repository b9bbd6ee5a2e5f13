"""Sphinx extension of the vbi manual: pages generated from the code, at every build.

- ``reference/<kind>.md``: one page per input file kind (case, bridge, vehicle, road, study),
  generated from the JSON Schema that :func:`vbi.commands.schema.schema` derives from the
  pydantic input models: every key with its type, unit, bounds, allowed values, default and
  whether it is required; the shipped example file of the kind below.
- ``reference/cli.md``: every command, option, default and choice, from vbi.cli's argparse
  parsers.
- ``schema/<kind>.schema.json`` in the built site (``html_extra_path``), the schemas that
  ``vbi schema KIND`` prints.

The generated files are not kept in git (``.gitignore``): they cannot drift from the code.
"""

from __future__ import annotations

import argparse
import json
import re
from pathlib import Path
from typing import Any

DOCS = Path(__file__).resolve().parent.parent
REFERENCE = DOCS / "reference"
EXTRA = DOCS / "_generated"

#: kind -> (title, example file relative to the repository root, what the example is)
KINDS: dict[str, tuple[str, str, str]] = {
    "case": ("Case files", "cases/2-axle-truck-ss-25m.yaml", "a crossing of the library"),
    "bridge": ("Bridge files", "bridges/ss-25m.yaml", "the default bridge of the library"),
    "vehicle": (
        "Vehicle files",
        "vbi/vehicle/library/2-axle-rigid.yaml",
        "a two-axle rigid truck of the library",
    ),
    "road": ("Road profiles", "cases/roads/joints-on-class-a.yaml", "a sum of components"),
    "study": ("Study files", "cases/studies/daf-speed-5-axle.yaml", "a DAF-speed study"),
    "traffic": (
        "Traffic files",
        "cases/traffic/two-lane-highway.yaml",
        "a two-lane highway with five truck classes",
    ),
}

_INTRO = {
    "case": "A case is what `vbi run` runs: a bridge, one or more vehicles with their motion, "
    "a road, the solver and the output. `bridge`, `vehicles[].model` and `road` take the "
    "documents of the {ref}`bridge <ref-bridge>`, {ref}`vehicle <ref-vehicle>` and "
    "{ref}`road <ref-road>` pages, inline or as a file name.",
    "bridge": "A bridge file is a beam (`kind: beam`, the default: spans, supports, "
    "sections) or another registered kind (`kind: modal`: the modes of a bridge, or of any "
    "finite-element model, see {doc}`../modal`). A case names it by library name "
    "(`vbi list bridges`), by path, or writes it inline.",
    "vehicle": "A vehicle file picks its model by `kind` (see {doc}`../vehicles` for the "
    "equations and the paper's symbols). A case names it by library name "
    "(`vbi list vehicles`), by path, or writes it inline under `vehicles[].model`.",
    "road": "A road is a case's `road:` mapping or a profile definition file "
    "(`vbi profile FILE`). It takes one of three forms: one profile (`profile: TYPE` with "
    "that type's keys), a sum of `components`, or separate `left` and `right` wheel tracks. "
    "The profile types are the `profile` values below; the theory is in "
    "{doc}`../theory/road`.",
    "study": "A study is what `vbi batch` runs: a base case swept over a grid (`sweep`) and "
    "random draws (`random`) of any of its keys, `repeats` road realisations each.",
    "traffic": "A traffic file is what `vbi traffic` runs: lanes with their flows (constant or "
    "by hour of the day), a fleet of truck classes with distributions of their properties, "
    "and the road, solver and output blocks of the events' cases (see {doc}`../traffic`).",
}


# --------------------------------------------------------------------------- input pages


def _label(kind: str, name: str) -> str:
    return f"ref-{kind}-{name.lower()}"


def _esc(text: str) -> str:
    return text.replace("|", "\\|").replace("\n", " ")


def _num(node: dict[str, Any]) -> str:
    bounds = []
    for key, sym in (
        ("exclusiveMinimum", ">"),
        ("minimum", "≥"),
        ("exclusiveMaximum", "<"),
        ("maximum", "≤"),
    ):
        if key in node:
            bounds.append(f"{sym} {node[key]:g}")
    unit = node.get("x-unit")
    text = "integer" if node.get("type") == "integer" else "number"
    if unit:
        text += f" ({unit})"
    if bounds:
        text += ", " + " and ".join(bounds)
    return text


#: The definitions of the page being written (set by :func:`input_page`).
_DEFS: dict[str, Any] = {}
#: Extra keys of the road and track models made from a profile component (vbi.input.road).
_FORM_KEYS = {"Road": "`seed`, `envelope`, `coherence`", "Track": "`envelope`"}


def _alias(name: str) -> tuple[str, str] | None:
    """(component definition, extra keys) of a road or track form made from a component."""
    m = re.fullmatch(r"(\w+?)(Road|Track)", name)
    if m and f"{m.group(1)}Spec" in _DEFS and m.group(1) != "Components":
        return f"{m.group(1)}Spec", _FORM_KEYS[m.group(2)]
    return None


def _target(name: str) -> str:
    """The definition a reference is documented under (a form: its component)."""
    alias = _alias(name)
    return alias[0] if alias else name


def _type(node: dict[str, Any], kind: str) -> str:
    """A schema node as words, references as links to their sections."""
    if "$ref" in node:
        name = node["$ref"].rsplit("/", 1)[-1]
        if name.endswith("File"):  # another kind of file: its own page
            other = name.removesuffix("File").lower()
            return f"a {{ref}}`{other} <ref-{other}>` mapping"
        alias = _alias(name)
        if alias:
            return (
                f"{{ref}}`{_title(alias[0])} <{_label(kind, alias[0])}>` profile (with {alias[1]})"
            )
        return f"{{ref}}`{_title(name)} <{_label(kind, name)}>`"
    if "const" in node:
        return f"`{json.dumps(node['const'])}`"
    if "enum" in node:
        return "one of " + ", ".join(f"`{json.dumps(v)}`" for v in node["enum"])
    for key in ("anyOf", "oneOf"):
        if key in node:
            parts = [_type(n, kind) for n in node[key] if n.get("type") != "null"]
            text = " or ".join(dict.fromkeys(parts))
            if any(n.get("type") == "null" for n in node[key]):
                text += " (or null)"
            return text
    t = node.get("type")
    if t in ("number", "integer"):
        return _num(node)
    if t == "array":
        items = node.get("prefixItems") or ([node["items"]] if "items" in node else [])
        inner = ", ".join(_type(i, kind) for i in items) if items else "any"
        text = f"list of {inner}"
        if "minItems" in node:
            text += f" (at least {node['minItems']})"
        return text
    if t == "object":
        extra = node.get("additionalProperties")
        if isinstance(extra, dict) and extra:
            return f"mapping of names to {_type(extra, kind)}"
        return "mapping"
    if t == "string":
        return "string" + (" (not empty)" if node.get("minLength") else "")
    if t == "boolean":
        return "true or false"
    if t == "null":
        return "null"
    return "any"


def _title(name: str) -> str:
    return name.removesuffix("Spec") or name


def _default(prop: dict[str, Any]) -> str:
    if "default" not in prop:
        return ""
    if prop["default"] is None:
        return "unset"
    return f"`{json.dumps(prop['default'])}`"


def _prose(text: str) -> str:
    """A model docstring (reST) as MyST: its summary and paragraphs, code blocks fenced."""
    lines = text.strip().splitlines()
    out: list[str] = []
    i = 0
    while i < len(lines):
        line = lines[i]
        if i + 1 < len(lines) and re.fullmatch(r"-{3,}", lines[i + 1].strip()):
            break  # a numpy-style section (Attributes, Parameters): the tables say it
        if line.rstrip().endswith("::"):
            out.append(line.rstrip()[:-1].rstrip(":") + ":" if line.strip() != "::" else "")
            block: list[str] = []
            i += 1
            while i < len(lines) and (not lines[i].strip() or lines[i].startswith(" ")):
                block.append(lines[i])
                i += 1
            while block and not block[-1].strip():
                block.pop()
            indent = min((len(b) - len(b.lstrip()) for b in block if b.strip()), default=0)
            out += ["", "```yaml", *[b[indent:] for b in block], "```", ""]
            continue
        out.append(line)
        i += 1
    md = "\n".join(out)
    role = r":[a-z]+:`~?([^`<]*?)(?: <[^>]*>)?`"
    md = re.sub(role, lambda m: f"`{m.group(1).split('.')[-1]}`", md)
    md = md.replace("``", "`")
    return md.strip()


def _attributes(text: str) -> dict[str, str]:
    """Key -> description from the numpy-style ``Attributes`` (or ``Parameters``) section of
    a model's docstring: ``E : float`` then its indented description."""
    lines = text.splitlines()
    out: dict[str, str] = {}
    inside, key = False, None
    for i, line in enumerate(lines):
        if i + 1 < len(lines) and re.fullmatch(r"-{3,}", lines[i + 1].strip()):
            inside = line.strip() in ("Attributes", "Parameters")
            key = None
            continue
        if not inside or re.fullmatch(r"-{3,}", line.strip()):
            continue
        head = re.match(r"^(\w+(?:, \w+)*)\s*:", line)
        if head and not line.startswith(" "):
            key = head.group(1).split(", ")
            for k in key:
                out[k] = ""
        elif key and line.strip():
            for k in key:
                out[k] = (out[k] + " " + line.strip()).strip()
    return {k: _prose(v) for k, v in out.items() if v}


def _unit_of(prop: dict[str, Any]) -> str | None:
    for node in [prop, *prop.get("anyOf", [])]:
        if "x-unit" in node:
            return node["x-unit"]
    return None


def _page_descriptions(defs: dict[str, Any]) -> dict[tuple[str, str | None], str]:
    """(key, unit) -> the description some model of the page gives it: for the models that
    inherit a key without re-describing it (a segment's section properties)."""
    out: dict[tuple[str, str | None], str] = {}
    for node in defs.values():
        described = _attributes(node.get("description", ""))
        for key, prop in node.get("properties", {}).items():
            if key in described:
                out.setdefault((key, _unit_of(prop)), described[key])
    return out


#: Filled per page by :func:`input_page`: descriptions shared between the page's models.
_SHARED: dict[tuple[str, str | None], str] = {}


def _section(kind: str, name: str, node: dict[str, Any], heading: str) -> list[str]:
    out = [f"({_label(kind, name)})=", f"{heading} {_title(node.get('title', name))}", ""]
    if node.get("description"):
        out += [_prose(node["description"]), ""]
    if "oneOf" in node or "anyOf" in node:
        choices = node.get("oneOf") or node.get("anyOf")
        disc = node.get("discriminator", {}).get("propertyName")
        how = f" (chosen by `{disc}`)" if disc else ""
        out += [f"One of{how}:", ""]
        out += [f"- {_type(c, kind)}" for c in choices]
        out.append("")
        return out
    props = node.get("properties", {})
    if not props:
        return out
    required = set(node.get("required", []))
    described = _attributes(node.get("description", ""))
    out += ["| key | type | default | what it is |", "|---|---|---|---|"]
    for key, prop in props.items():
        text = _type(prop, kind)
        what = described.get(key, "") or _SHARED.get((key, _unit_of(prop)), "")
        if not what and prop.get("description") and "$ref" not in prop and "anyOf" not in prop:
            what = prop["description"]
        default = "**required**" if key in required else _default(prop)
        out.append(f"| `{key}` | {_esc(text)} | {_esc(default)} | {_esc(what)} |")
    if node.get("additionalProperties") is False:
        out += ["", "Other keys are errors."]
    out.append("")
    return out


def _order(top: dict[str, Any], defs: dict[str, Any]) -> list[str]:
    """The definitions in the order they are first referred to from the top."""
    seen: list[str] = []

    def walk(item: Any) -> None:
        if isinstance(item, dict):
            ref = item.get("$ref")
            if isinstance(ref, str):
                name = _target(ref.rsplit("/", 1)[-1])
                if name.endswith("File"):
                    return  # documented on its own page
                if name not in seen and name in defs:
                    seen.append(name)
                    walk(defs[name])
            for key, value in item.items():
                if key != "$defs":
                    walk(value)
        elif isinstance(item, list):
            for value in item:
                walk(value)

    walk(top)
    return seen


def input_page(kind: str, schema: dict[str, Any]) -> str:
    title, example, what = KINDS[kind]
    defs = schema["$defs"]
    _SHARED.clear()
    _SHARED.update(_page_descriptions(defs))
    _DEFS.clear()
    _DEFS.update(defs)
    out = [
        "<!-- generated by docs/_ext/vbi_docs.py from the input models: do not edit -->",
        f"(ref-{kind})=",
        f"# {title}",
        "",
        _INTRO[kind],
        "",
        "Files are YAML 1.2 (`1e6` is a number, `yes` a string), SI units; unknown keys are "
        "errors; `vbi validate FILE` checks a file and names every problem with its key "
        f"path and line. The JSON Schema of these files is `vbi schema {kind}`, published "
        f'as <a href="../schema/{kind}.schema.json">schema/{kind}.schema.json</a>; an '
        "editor with a YAML language server completes and checks a file whose first line "
        f"is `# yaml-language-server: $schema=<path or URL of {kind}.schema.json>`.",
        "",
        "## Example",
        "",
        f"`{example}`, {what}:",
        "",
        f"```{{literalinclude}} ../../{example}",
        ":language: yaml",
        "```",
        "",
        "## Keys",
        "",
    ]
    top = {k: v for k, v in schema.items() if k != "$defs"}
    top["title"] = title.removesuffix("s").removesuffix(" file") + " file (top level)"
    out += _section(kind, "top", top, "###")
    for name in _order(top, defs):
        out += _section(kind, name, defs[name], "###")
    return "\n".join(out).rstrip() + "\n"


# --------------------------------------------------------------------------- commands


def _flags(action: argparse.Action) -> str:
    if not action.option_strings:
        return f"`{action.metavar or action.dest}`"
    return ", ".join(f"`{f}`" for f in action.option_strings)


def _value(action: argparse.Action) -> str:
    if action.nargs == 0:
        return ""
    if action.choices is not None:
        return " \\| ".join(f"`{c}`" for c in action.choices)
    metavar = action.metavar or action.dest.upper()
    if isinstance(metavar, tuple):
        metavar = " ".join(metavar)
    return f"`{_esc(str(metavar))}`" + (" ..." if action.nargs in ("+", "*") else "")


def cli_page() -> str:
    from vbi.cli import build_parser

    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    out = [
        "<!-- generated by docs/_ext/vbi_docs.py from vbi.cli's parsers: do not edit -->",
        "(ref-cli)=",
        "# Command reference",
        "",
        "Every command prints its results on stdout and its logs on stderr; `--json` prints "
        "one JSON object and nothing else. Exit status: 0 ok, 1 a bad input file or a failed "
        "run, 2 a usage error (an unknown option or option value, a malformed `--set`).",
        "",
    ]
    for name, p in sub.choices.items():
        out += [f"(ref-cli-{name})=", f"## `vbi {name}`", ""]
        if p.description:
            out += [p.description.replace("%%", "%"), ""]
        usage = " ".join(p.format_usage().removeprefix("usage: ").split())
        out += ["```text", usage, "```", ""]
        rows = [a for a in p._actions if not isinstance(a, argparse._HelpAction)]
        if rows:
            out += ["| argument | value | default | what it does |", "|---|---|---|---|"]
            for a in rows:
                default = a.default
                shown = (
                    ""
                    if default in (None, False, argparse.SUPPRESS) or a.nargs == 0
                    else f"`{default}`"
                )
                text = (a.help or "").replace("%(default)s", str(default)).replace("%%", "%")
                out.append(f"| {_flags(a)} | {_value(a)} | {_esc(shown)} | {_esc(text)} |")
            out.append("")
    return "\n".join(out).rstrip() + "\n"


# --------------------------------------------------------------------------- sphinx


def _write(path: Path, text: str) -> None:
    """Write only when the text changed (Sphinx rebuilds what is newer)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    if not path.exists() or path.read_text() != text:
        path.write_text(text)


def generate() -> None:
    from vbi.commands.schema import SCHEMA_KINDS, schema

    for kind in SCHEMA_KINDS:
        s = schema(kind)
        _write(EXTRA / "schema" / f"{kind}.schema.json", json.dumps(s, indent=2) + "\n")
        _write(REFERENCE / f"{kind}.md", input_page(kind, s))
    _write(REFERENCE / "cli.md", cli_page())


def _on_init(app, config) -> None:
    generate()


def setup(app):
    app.connect("config-inited", _on_init)
    return {"parallel_read_safe": True, "parallel_write_safe": True}


if __name__ == "__main__":
    generate()
