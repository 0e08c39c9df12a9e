"""The IK package's contract: no private name crosses a module, the package
exports its public API, and the tests use only that."""

from __future__ import annotations

import ast
from pathlib import Path

import nurbscli.robot.ik as ik

ROOT = Path(__file__).resolve().parents[1]
IK_SOURCES = sorted((ROOT / "nurbscli" / "robot" / "ik").glob("*.py")) + [
    ROOT / "nurbscli" / "robot" / "kinematics.py"
]
IK_TESTS = [ROOT / "tests" / name for name in ("test_ik.py", "test_robot.py", "test_ik_pose.py")]


def _private_imports(path: Path) -> list[str]:
    """'from nurbscli... import _name' statements in a file (anywhere in it)."""
    out = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and (node.module or "").startswith("nurbscli"):
            out += [
                f"{path.name}:{node.lineno} {node.module}.{a.name}"
                for a in node.names
                if a.name.startswith("_")
            ]
    return out


def test_no_private_name_is_imported_across_modules():
    bad = [
        hit for p in IK_SOURCES + [t for t in IK_TESTS if t.exists()] for hit in _private_imports(p)
    ]
    assert not bad, bad


def test_tests_import_only_the_public_api_of_the_ik_package():
    for path in (t for t in IK_TESTS if t.exists()):
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and (node.module or "").startswith(
                "nurbscli.robot.ik"
            ):
                assert node.module == "nurbscli.robot.ik", f"{path.name}:{node.lineno}"
                names = {a.name for a in node.names}
                assert names <= set(ik.__all__), f"{path.name}:{node.lineno} {names}"


def test_the_package_exports_what_it_lists():
    for name in ik.__all__:
        assert not name.startswith("_") and hasattr(ik, name), name
    exported = {n for n in vars(ik) if not n.startswith("_")}
    submodules = {n for n in exported if type(getattr(ik, n)).__name__ == "module"}
    assert exported - submodules == set(ik.__all__)


def test_no_function_is_longer_than_80_lines():
    long = []
    for path in IK_SOURCES:
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                length = node.end_lineno - node.lineno + 1
                if length > 80:
                    long.append(f"{path.name}:{node.lineno} {node.name} {length}")
    assert not long, long
