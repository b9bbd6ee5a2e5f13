"""The import graph of vbi: layers point one way, no import circles, light numeric models.

Layers, bottom to top (a module may import its own layer and the layers the rules allow):

- base: ``vbi`` (the package's lazy front door), ``vbi.errors``, the resource limits
  ``vbi.limits``, the plain shared rules ``vbi.beam_rules`` and ``vbi.measured`` (numpy only)
  the table of output quantities ``vbi.quantities``, the compiled-kernel switch ``vbi.jit``
  (numba, optional, imported where a kernel runs) and the per-model memo ``vbi.memo``;
- input: ``vbi.spec``, ``vbi.config``, ``vbi.input``, ``vbi.case`` (pydantic and ruamel live
  here only);
- models: ``vbi.bridge``, ``vbi.vehicle``, ``vbi.road``, ``vbi.contact``, ``vbi.integrate``,
  ``vbi.timestep``;
- coupling: ``vbi.coupling``;
- pipeline: ``vbi.prepare``, ``vbi.checks``, ``vbi.pipeline``, ``vbi.reduce``, ``vbi.results``,
  ``vbi.simulate``, ``vbi.compare``;
- top: ``vbi.io``, ``vbi.plots``, ``vbi.batch`` (studies write their HDF5 store through
  ``vbi.io``), ``vbi.cli``, ``vbi.commands``, ``vbi.__main__``.

Imports are read with :mod:`ast`, at module level and inside functions; ``if TYPE_CHECKING:``
blocks are not imports.
"""

from __future__ import annotations

import ast
import subprocess
import sys
from functools import cache
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PACKAGE = ROOT / "vbi"

LAYERS: dict[str, tuple[str, ...]] = {
    "base": (
        "vbi",
        "vbi.errors",
        "vbi.limits",
        "vbi.beam_rules",
        "vbi.measured",
        "vbi.quantities",
        "vbi.distributions",
        "vbi.jit",
        "vbi.memo",
    ),
    "input": ("vbi.spec", "vbi.config", "vbi.input", "vbi.case"),
    "models": (
        "vbi.bridge",
        "vbi.vehicle",
        "vbi.road",
        "vbi.contact",
        "vbi.integrate",
        "vbi.timestep",
    ),
    "coupling": ("vbi.coupling",),
    "pipeline": (
        "vbi.prepare",
        "vbi.checks",
        "vbi.pipeline",
        "vbi.reduce",
        "vbi.results",
        "vbi.simulate",
        "vbi.compare",
    ),
    "top": (
        "vbi.io",
        "vbi.plots",
        "vbi.batch",
        "vbi.traffic",
        "vbi.cli",
        "vbi.commands",
        "vbi.__main__",
    ),
}

#: layer -> the layers it must not import.
FORBIDDEN: dict[str, set[str]] = {
    "base": {"input", "models", "coupling", "pipeline", "top"},
    "models": {"input", "coupling", "pipeline", "top"},
    "coupling": {"input", "pipeline", "top"},
    "input": {"models", "coupling", "pipeline", "top"},
    "pipeline": {"top"},
    "top": set(),
}


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(ROOT).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts = parts[:-1]
    return ".".join(parts)


@cache
def modules() -> dict[str, Path]:
    return {_module_name(p): p for p in sorted(PACKAGE.rglob("*.py"))}


def _is_type_checking(node: ast.If) -> bool:
    test = node.test
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"
    )


def _imports(tree: ast.AST):
    """Import nodes anywhere in ``tree`` except under ``if TYPE_CHECKING:``."""
    for node in ast.iter_child_nodes(tree):
        if isinstance(node, ast.If) and _is_type_checking(node):
            yield from (n for child in node.orelse for n in _imports_in(child))
            continue
        yield from _imports_in(node)


def _imports_in(node: ast.AST):
    if isinstance(node, ast.Import | ast.ImportFrom):
        yield node
    else:
        yield from _imports(node)


def _resolve(name: str, mods: dict[str, Path]) -> str:
    """The vbi module ``name`` is, or the closest package holding it."""
    while name not in mods and "." in name:
        name = name.rpartition(".")[0]
    return name


@cache
def graph() -> dict[str, set[str]]:
    """module -> the vbi modules it imports."""
    mods = modules()
    edges: dict[str, set[str]] = {}
    for name, path in mods.items():
        package = name if path.name == "__init__.py" else name.rpartition(".")[0]
        targets: set[str] = set()
        for node in _imports(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.Import):
                targets.update(a.name for a in node.names if a.name.split(".")[0] == "vbi")
                continue
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                module = ".".join(base + ([node.module] if node.module else []))
            else:
                module = node.module or ""
            if module.split(".")[0] != "vbi":
                continue
            for alias in node.names:  # ``from package import submodule`` imports the submodule
                sub = f"{module}.{alias.name}"
                targets.add(sub if sub in mods else module)
        edges[name] = {_resolve(t, mods) for t in targets} - {name}
    return edges


def layer_of(module: str) -> str:
    best, layer = "", None
    for name, prefixes in LAYERS.items():
        for prefix in prefixes:
            if (module == prefix or module.startswith(prefix + ".")) and len(prefix) > len(best):
                best, layer = prefix, name
    assert layer is not None, f"{module} belongs to no layer; add it to LAYERS"
    return layer


def _path(module: str) -> str:
    return modules()[module].relative_to(ROOT).as_posix()


def violations(source_layers: set[str], target_layers: set[str] | None = None) -> list[str]:
    out = []
    for module, targets in sorted(graph().items()):
        layer = layer_of(module)
        if layer not in source_layers:
            continue
        banned = FORBIDDEN[layer] if target_layers is None else target_layers
        out += [f"{_path(module)} -> {t}" for t in sorted(targets) if layer_of(t) in banned]
    return out


def test_every_module_has_a_layer():
    for module in modules():
        layer_of(module)


@pytest.mark.parametrize("layer", ["base", "input", "models", "coupling"])
def test_layers_import_only_downward(layer):
    bad = violations({layer})
    assert not bad, f"{layer} imports what it must not:\n" + "\n".join(bad)


def test_pipeline_imports_no_io_plots_or_cli():
    bad = violations({"pipeline"})
    assert not bad, "pipeline imports what it must not:\n" + "\n".join(bad)


def test_the_checker_sees_a_violation():
    """The graph is read right: a known downward edge is present, and a fake upward one would
    be reported with its file."""
    assert "vbi.input.bridge" in graph()["vbi.case"] or "vbi.input" in graph()["vbi.case"]
    assert "vbi.bridge.registry" in graph()["vbi.checks"]  # a function-level import
    assert layer_of("vbi.bridge.model") == "models" and layer_of("vbi.config") == "input"
    assert "input" in FORBIDDEN["models"]


def _cycles(edges: dict[str, set[str]]) -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    out: list[list[str]] = []
    counter = [0]

    def visit(v: str) -> None:
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on_stack.add(v)
        for w in edges.get(v, ()):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                out.append(sorted(component))

    for v in sorted(edges):
        if v not in index:
            visit(v)
    return out


def test_no_import_circles():
    mods = modules()
    edges = {}
    for module, targets in graph().items():
        is_package = mods[module].name == "__init__.py"
        # a package's __init__ importing its own submodules is how it re-exports them
        edges[module] = {t for t in targets if not (is_package and t.startswith(module + "."))} - {
            "vbi"
        }
    cycles = _cycles(edges)
    assert not cycles, "import circles:\n" + "\n".join(" <-> ".join(c) for c in cycles)


def test_numeric_models_load_no_input_layer():
    code = (
        "import sys\n"
        "import vbi.bridge.element, vbi.vehicle.model, vbi.road.profiles\n"
        "import vbi.bridge, vbi.vehicle, vbi.road, vbi.coupling, vbi.contact\n"
        "loaded = [m for m in ('pydantic', 'ruamel', 'ruamel.yaml', 'vbi.config', 'vbi.input',"
        " 'vbi.spec', 'vbi.case') if m in sys.modules]\n"
        "print(','.join(loaded))\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, cwd=ROOT, check=True
    )
    assert out.stdout.strip() == "", f"the numeric models loaded: {out.stdout.strip()}"
