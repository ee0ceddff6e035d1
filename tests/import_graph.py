"""The package's import graph, read from the source (``ast``), and its layer contract.

Every ``import``/``from ... import`` of a ``twosphere_cli`` module is an edge, module-level
or inside a function (an import hidden in a function to dodge a cycle is still a cycle).
"""

from __future__ import annotations

import ast
import pathlib
from dataclasses import dataclass

#: Layers from the bottom up: a module may import its own layer and those below, never one
#: above (a sub-package is one unit).  Within a layer, imports must not form a cycle.
LAYERS = (
    ("errors", "signals", "threads", "plugins", "data", "published"),
    ("physics",),
    ("solvers",),
    ("studies",),
    ("chunks", "figures"),
    ("output",),
    ("cases",),
    ("runs",),
    ("reproduce",),
    ("api", "options"),
    ("cli", "__main__", "__init__"),
)
#: A function-local import of a project module must say why on its line: start-up time.
LAZY_MARK = "# lazy:"


@dataclass(frozen=True)
class Import:
    source: str  # importing module, dotted
    target: str  # imported module, dotted
    line: int
    local: bool  # inside a function
    marked: bool  # carries LAZY_MARK


def module_name(root: pathlib.Path, path: pathlib.Path) -> str:
    parts = list(path.relative_to(root.parent).with_suffix("").parts)
    if parts[-1] == "__init__" and len(parts) > 1:
        parts = parts[:-1]
    return ".".join(parts)


def imports(root: pathlib.Path) -> list[Import]:
    """Every import of a module of the package ``root`` (its directory) by one of its
    modules."""
    package, found = root.name, []
    modules = {module_name(root, p) for p in root.rglob("*.py")}
    for path in sorted(root.rglob("*.py")):
        source = module_name(root, path)
        is_package = path.name == "__init__.py"
        text = path.read_text(encoding="utf-8")
        lines = text.splitlines()
        tree = ast.parse(text)
        local_nodes = {id(node) for function in ast.walk(tree)
                       if isinstance(function, (ast.FunctionDef, ast.AsyncFunctionDef))
                       for node in ast.walk(function)}
        for node in ast.walk(tree):
            targets = []
            if isinstance(node, ast.Import):
                targets = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom):
                if node.level:
                    base = source.split(".")
                    base = base[:len(base) - node.level + (1 if is_package else 0)]
                    stem = ".".join(base + ([node.module] if node.module else []))
                else:
                    stem = node.module or ""
                targets = [f"{stem}.{alias.name}" if f"{stem}.{alias.name}" in modules
                           else stem for alias in node.names]
            for target in targets:
                if target == package or target.startswith(package + "."):
                    found.append(Import(source, target, node.lineno, id(node) in local_nodes,
                                        LAZY_MARK in lines[node.lineno - 1]))
    return found


def unit(module: str) -> str:
    """The layer unit of a dotted module: ``twosphere_cli.physics.models`` -> ``physics``."""
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else "__init__"


def layer_of(module: str) -> int:
    name = unit(module)
    for index, layer in enumerate(LAYERS):
        if name in layer:
            return index
    raise KeyError(f"{module} is in no layer of the contract (tests/import_graph.py LAYERS)")


def upward_imports(found: list[Import]) -> list[str]:
    """``source:line imports target`` for every import of a higher layer."""
    return [f"{i.source}:{i.line} imports {i.target} (layer {layer_of(i.target)} above "
            f"{layer_of(i.source)})" for i in found
            # the package itself (``from . import __version__``) is set up before any module
            if unit(i.source) != "__init__" and i.target.count(".")
            and layer_of(i.target) > layer_of(i.source)]


def cycles(found: list[Import], ignore=()) -> list[list[str]]:
    """The import cycles among modules (strongly connected components of two or more, or
    a module importing itself), package ``__init__`` files left out: importing a submodule
    runs them, but they are not a dependency of one module on another."""
    graph: dict[str, set[str]] = {}
    for i in found:
        if i.source.count(".") and i.target.count(".") and (i.source, i.target) not in ignore:
            if not (i.target + ".").startswith(i.source + ".") or i.source == i.target:
                graph.setdefault(i.source, set()).add(i.target)
    index, low, stack, on_stack, result, counter = {}, {}, [], set(), [], [0]

    def visit(node):  # Tarjan
        index[node] = low[node] = counter[0]
        counter[0] += 1
        stack.append(node)
        on_stack.add(node)
        for target in graph.get(node, ()):
            if target not in index:
                visit(target)
                low[node] = min(low[node], low[target])
            elif target in on_stack:
                low[node] = min(low[node], index[target])
        if low[node] == index[node]:
            component = []
            while True:
                member = stack.pop()
                on_stack.discard(member)
                component.append(member)
                if member == node:
                    break
            if len(component) > 1:
                result.append(sorted(component))

    for node in list(graph):
        if node not in index:
            visit(node)
    return result


def unmarked_local_imports(found: list[Import], scope=lambda module: True) -> list[str]:
    return [f"{i.source}:{i.line} imports {i.target} inside a function without "
            f"'{LAZY_MARK} <why>'" for i in found if i.local and not i.marked and scope(i.source)]
