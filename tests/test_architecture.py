"""The layering docs/architecture.md states is the layering the code has.

Its import table lists, per package, the first-party packages the package's modules import
(at module level or inside functions); this test reads the table and the sources, so the
table cannot drift. A row per top-level package, and one per hardware
subpackage (a subpackage without a row counts as its parent). The core (scenes, planning,
primitives, tasks) imports neither Drake nor the hardware layer, and no two packages import
each other, however indirectly.
"""

from __future__ import annotations

import ast
import pathlib
import re

import pytest

ROOT = pathlib.Path(__file__).resolve().parents[1]
PACKAGE = ROOT / "primpc_drake"
ARCHITECTURE = ROOT / "docs" / "architecture.md"
CORE = ("scenes", "planning", "primitives", "tasks")


def documented() -> dict[str, set[str]]:
    """package -> the first-party packages its row says it imports."""
    text = ARCHITECTURE.read_text()
    rows = re.findall(r"^\| `primpc_drake/([a-z_/]+)/` \|[^|]*\| ([^|]*) \|$", text, re.M)
    assert rows, f"{ARCHITECTURE}: no import table rows (| `primpc_drake/PKG/` | holds | imports |)"
    table = {name.replace("/", "."): set(re.findall(r"`([a-z_.]+)`", imports)) for name, imports in rows}
    return table


def package_of(module: str, packages: set[str]) -> str:
    """The longest listed package holding ``module`` (dotted, without ``primpc_drake.``)."""
    parts = module.split(".")
    for n in range(len(parts), 0, -1):
        if ".".join(parts[:n]) in packages:
            return ".".join(parts[:n])
    return module


def imports_of(path: pathlib.Path) -> set[str]:
    """Every ``primpc_drake.*`` and third-party top-level module ``path`` imports."""
    names = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names.add(node.module)
            if node.module == "primpc_drake" or node.module.startswith("primpc_drake."):
                names.update(f"{node.module}.{alias.name}" for alias in node.names)
    return names


def actual(packages: set[str]) -> tuple[dict[str, set[str]], dict[str, set[str]]]:
    """(package -> first-party packages it imports, package -> third-party modules)."""
    first, third = {p: set() for p in packages}, {p: set() for p in packages}
    for path in sorted(PACKAGE.rglob("*.py")):
        module = ".".join(path.relative_to(PACKAGE).with_suffix("").parts)
        if module == "__init__":
            continue
        mine = package_of(module, packages)
        for name in imports_of(path):
            if name.startswith("primpc_drake."):
                other = package_of(name.removeprefix("primpc_drake."), packages)
                if other in packages and other != mine:
                    first[mine].add(other)
            elif name != "primpc_drake":
                third[mine].add(name.split(".")[0])
    return first, third


def test_every_package_has_a_row_and_every_row_a_package():
    table = documented()
    on_disk = {
        ".".join(p.parent.relative_to(PACKAGE).parts) for p in PACKAGE.rglob("__init__.py") if p.parent != PACKAGE
    }
    top = {p for p in on_disk if "." not in p}
    hardware = {p for p in on_disk if p.startswith("hardware.")}
    assert top | hardware <= set(table) <= on_disk


def test_the_import_table_is_what_the_code_imports():
    table = documented()
    first, _ = actual(set(table))
    drift = {p: {"table": sorted(table[p]), "code": sorted(first[p])} for p in table if table[p] != first[p]}
    assert not drift, f"{ARCHITECTURE}'s import table differs from the code: {drift}"


def test_no_two_packages_import_each_other_even_indirectly():
    first, _ = actual(set(documented()))

    def reaches(start: str) -> set[str]:
        seen, todo = set(), list(first[start])
        while todo:
            p = todo.pop()
            if p not in seen:
                seen.add(p)
                todo.extend(first.get(p, ()))
        return seen

    cycles = sorted(p for p in first if p in reaches(p))
    assert cycles == []


@pytest.mark.parametrize("package", CORE)
def test_the_core_imports_neither_drake_nor_the_hardware_layer(package):
    first, third = actual(set(documented()))
    assert not {"pydrake", "drake", "can", "lcm"} & third[package]
    assert not {p for p in first[package] if p.split(".")[0] in ("hardware", "systems", "diagrams", "run", "cli")}


def test_nothing_imports_the_command_line_and_argparse_lives_only_there():
    first, third = actual(set(documented()))
    assert [p for p in first if "cli" in first[p]] == []
    assert sorted(p for p in third if "argparse" in third[p] and p != "cli") == []
