"""The package's layers, read from its import graph with ast: each module imports only its own
layer and the layers below it, the graph has no cycle, and nothing of the package is imported
inside a function except the modules that need an optional extra (torch, Stable-Baselines3,
PyYAML), which are imported only where they are used."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
#: Where each installed package lives in the repository (pyproject's package-dir).
FOLDERS = {
    "mr_suspension_env": ROOT / "mr_suspension_env",
    "mr_suspension_env.controllers": ROOT / "controllers",
    "mr_suspension_env.benchmark": ROOT / "benchmark",
    "mr_suspension_env.agents": ROOT / "agents",
}
#: The layers, bottom to top: a module's layer is that of the longest prefix listed.
LAYERS = (
    ("mr_suspension_env.base",),
    (
        "mr_suspension_env.vehicle",
        "mr_suspension_env.dampers",
        "mr_suspension_env.roads",
        "mr_suspension_env.metrics",
        "mr_suspension_env.weighting",
        "mr_suspension_env.sensors",
    ),
    ("mr_suspension_env.engine",),
    ("mr_suspension_env.estimation", "mr_suspension_env.body_estimation"),
    ("mr_suspension_env.envs",),
    ("mr_suspension_env.frequency", "mr_suspension_env.wrappers", "mr_suspension_env.fingerprint"),
    ("mr_suspension_env.controllers",),
    ("mr_suspension_env.benchmark",),
    ("mr_suspension_env.agents",),
    # the command line composes everything below it
    (
        "mr_suspension_env.cli",
        "mr_suspension_env.benchmark.cli",
        "mr_suspension_env.benchmark.trained",
        "mr_suspension_env.agents.cli",
        "mr_suspension_env",
    ),
)
#: Modules that need an optional extra (torch, Stable-Baselines3, PyYAML, Ray): the rest of the
#: package imports them inside the functions that use them only.
OPTIONAL = (
    "mr_suspension_env.dampers.anfis_training",
    "mr_suspension_env.agents.config",
    "mr_suspension_env.agents.train",
    "mr_suspension_env.agents.resume",
    "mr_suspension_env.agents.policy",
    "mr_suspension_env.agents.vec_env",
    "mr_suspension_env.agents.sweep",
    "mr_suspension_env.agents.imitation",
)
#: Imported at the top of a module although they are above it: none.
EXCEPTIONS: set[tuple[str, str]] = set()


def modules() -> dict[str, Path]:
    found = {}
    for package, folder in FOLDERS.items():
        for path in folder.rglob("*.py"):
            parts = path.relative_to(folder).with_suffix("").parts
            name = ".".join((package, *parts))
            found[name.removesuffix(".__init__")] = path
    return found


MODULES = modules()


def layer(name: str) -> int:
    """The layer of the longest prefix listed; the package itself matches only its own
    ``__init__``, so a module missing from LAYERS fails rather than landing on top."""
    best, rank = -1, None
    for k, prefixes in enumerate(LAYERS):
        for prefix in prefixes:
            below = name.startswith(prefix + ".") and prefix != "mr_suspension_env"
            if (name == prefix or below) and len(prefix) > best:
                best, rank = len(prefix), k
    assert rank is not None, f"{name} is in no layer: add it to LAYERS"
    return rank


def imports(name: str) -> list[tuple[str, bool, int]]:
    """(module of ours imported, at the module's top level, line) for every import."""
    path = MODULES[name]
    tree = ast.parse(path.read_text())
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    top = {id(node) for node in tree.body}
    top |= {id(n) for node in tree.body if isinstance(node, ast.If) for n in node.body}
    found = []
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                base = ".".join([*package.split(".")[: len(package.split(".")) - node.level + 1],
                                 *([base] if base else [])])  # fmt: skip
            targets = [f"{base}.{a.name}" if f"{base}.{a.name}" in MODULES else base
                       for a in node.names]  # fmt: skip
        else:
            continue
        for target in targets:
            while target and target not in MODULES:
                target = target.rpartition(".")[0]
            if target:
                found.append((target, id(node) in top, node.lineno))
    return found


def optional(name: str) -> bool:
    return name in OPTIONAL


def test_the_package_is_read() -> None:
    # the mapped folders are found and in their layers
    assert layer("mr_suspension_env.controllers.lqr") > layer("mr_suspension_env.envs.vector")
    assert len(MODULES) > 50


@pytest.mark.parametrize("name", sorted(MODULES))
def test_imports_go_down_the_layers(name: str) -> None:
    for target, at_top, line in imports(name):
        where = f"{MODULES[name].relative_to(ROOT)}:{line} imports {target}"
        if optional(target):
            assert optional(name) or not at_top, f"{where} at the top: it needs an optional extra"
            continue
        assert at_top or target.startswith(name.rpartition(".")[0] + ".__"), (
            f"{where} inside a function: import it at the top (an import cycle is a layering "
            "fault to mend, not to hide)"
        )
        if (name, target) not in EXCEPTIONS:
            assert layer(target) <= layer(name), f"{where}, a layer above it"


def test_the_import_graph_has_no_cycle() -> None:
    graph = {name: {t for t, top, _ in imports(name) if top and t != name} for name in MODULES}
    done, path = set(), []

    def visit(node: str) -> None:
        if node in path:
            raise AssertionError("import cycle: " + " -> ".join([*path[path.index(node) :], node]))
        if node in done:
            return
        path.append(node)
        for nxt in sorted(graph[node]):
            # a package's __init__ imports its submodules, which import the package: not a cycle
            if not node.startswith(nxt + "."):
                visit(nxt)
        path.pop()
        done.add(node)

    for name in sorted(graph):
        visit(name)


def test_the_wheel_lists_every_package() -> None:
    """pyproject's hand-kept package list names every folder with an ``__init__.py``: one it
    misses would import in an editable install and be missing from a wheel."""
    tomllib = pytest.importorskip("tomllib")
    config = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]
    found = {name for name, path in MODULES.items() if path.name == "__init__.py"}
    assert set(config["packages"]) == found
    assert {f"mr_suspension_env.{k}" for k in ("controllers", "benchmark", "agents")} == {
        name for name in config["package-dir"]
    }
