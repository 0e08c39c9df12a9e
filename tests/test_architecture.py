"""The code's shape, checked: functions a reader can hold, module contracts, layering."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PACKAGE = ROOT / "nurbscli"
MAX_FUNCTION_LINES = 80
MAX_MODULE_LINES = 400
# The packages whose __init__ is their contract: tests import from these only.
CONTRACTS = {"curve", "plan", "robot", "robot.ik", "job", "io", "plotting", "cli"}
# Modules (not packages) whose public names tests may import directly: the
# kinematics' chain is the reference the IK's derivatives are tested against.
PUBLIC_MODULES = {"nurbscli.robot.kinematics"}


def _modules():
    return sorted(PACKAGE.rglob("*.py"))


def test_no_function_is_longer_than_a_reader_can_hold():
    long = []
    for path in _modules():
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                lines = node.end_lineno - node.lineno + 1
                if lines > MAX_FUNCTION_LINES:
                    long.append(f"{path.relative_to(ROOT)}:{node.lineno} {node.name} ({lines})")
    assert not long, "functions over 80 lines:\n" + "\n".join(long)


def test_no_module_is_a_book():
    big = [
        f"{p.relative_to(ROOT)} ({n})"
        for p in _modules()
        if (n := len(p.read_text().splitlines())) > MAX_MODULE_LINES
    ]
    assert not big, big


def _imports(path: Path):
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            yield node.module, [a.name for a in node.names]


def test_no_underscore_name_crosses_a_module_boundary():
    crossing = [
        f"{path.relative_to(ROOT)}: from {module} import {name}"
        for path in _modules()
        for module, names in _imports(path)
        if module.startswith("nurbscli")
        for name in names
        if name.startswith("_") and not name.startswith("__")
    ]
    assert not crossing, "\n".join(crossing)


@pytest.mark.parametrize("path", sorted((ROOT / "tests").glob("test_*.py")), ids=lambda p: p.name)
def test_tests_use_the_packages_public_names(path):
    inner = []
    for module, names in _imports(path):
        parts = module.split(".")
        if parts[0] != "nurbscli" or len(parts) < 3 or module in PUBLIC_MODULES:
            continue
        if ".".join(parts[1:]) in CONTRACTS:  # the package itself (robot.ik)
            continue
        package = ".".join(parts[1:-1])
        if package in CONTRACTS or ".".join(parts[1:3]) == "robot.ik":
            inner.append(f"from {module} import {', '.join(names)}")
    assert not inner, "import these from the package instead:\n" + "\n".join(inner)


def test_the_core_imports_no_shell():
    """curve/ and plan/ compute: they import neither the CLI, nor io, nor matplotlib."""
    bad = []
    for sub in ("curve", "plan"):
        for path in (PACKAGE / sub).rglob("*.py"):
            for module, _ in _imports(path):
                if module.startswith(("nurbscli.cli", "nurbscli.io", "nurbscli.job", "matplotlib")):
                    bad.append(f"{path.relative_to(ROOT)}: {module}")
    assert not bad, bad
