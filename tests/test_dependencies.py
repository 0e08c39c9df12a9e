"""The project's hold on its dependencies: public API only, and floors that are checked.

The floors in pyproject.toml are tested by the floor environment of .ci/run
(`make floor`), which installs exactly .ci/floor-requirements.txt and runs the
tests marked ``floor``.
"""

from __future__ import annotations

import ast
import io
import re
import sys
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PACKAGE = ROOT / "nurbscli"
FLOOR_REQUIREMENTS = ROOT / ".ci" / "floor-requirements.txt"


# -- no private imports ----------------------------------------------------------------
def _is_private(part: str) -> bool:
    return part.startswith("_") and not (part.startswith("__") and part.endswith("__"))


def _third_party(module: str) -> bool:
    top = module.split(".")[0]
    return top != "nurbscli" and top not in sys.stdlib_module_names


def private_imports(source: str, filename: str = "<source>") -> list[str]:
    """Every reach into a private part of a third-party package in ``source``.

    ``import X._y``, ``from X._y import z``, ``from X import _y``, an attribute
    ``X._y`` of an imported third-party module ``X``, and ``importlib.import_module``
    or ``__import__`` of such a name; X is anything but nurbscli and the standard
    library, and a dunder (``__version__``, ``__mro__``) is not private.
    """
    found: list[str] = []
    tree = ast.parse(source, filename)
    modules: set[str] = set()  # local names bound to third-party modules

    def where(node: ast.AST) -> str:
        return f"{filename}:{node.lineno}"

    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for alias in node.names:
                if not _third_party(alias.name):
                    continue
                if any(_is_private(p) for p in alias.name.split(".")):
                    found.append(f"{where(node)}: import {alias.name}")
                modules.add(alias.asname or alias.name.split(".")[0])
        elif isinstance(node, ast.ImportFrom):
            if node.level or not node.module or not _third_party(node.module):
                continue
            if any(_is_private(p) for p in node.module.split(".")):
                found.append(f"{where(node)}: from {node.module} import ...")
            for alias in node.names:
                if _is_private(alias.name):
                    found.append(f"{where(node)}: from {node.module} import {alias.name}")
        elif isinstance(node, ast.Call):
            func = node.func
            name = func.attr if isinstance(func, ast.Attribute) else getattr(func, "id", "")
            if name in ("import_module", "__import__") and node.args:
                arg = node.args[0]
                if (
                    isinstance(arg, ast.Constant)
                    and isinstance(arg.value, str)
                    and _third_party(arg.value)
                    and any(_is_private(p) for p in arg.value.split("."))
                ):
                    found.append(f"{where(node)}: {name}({arg.value!r})")
    for node in ast.walk(tree):
        # X._y where X names an imported third-party module (X.a._b too)
        if isinstance(node, ast.Attribute) and _is_private(node.attr):
            base = node.value
            while isinstance(base, ast.Attribute):
                base = base.value
            if isinstance(base, ast.Name) and base.id in modules:
                found.append(f"{where(node)}: {ast.unparse(node)}")
    return found


@pytest.mark.parametrize(
    "source",
    [
        "import typer._click",
        "import typer._click as c",
        "from typer._click import UsageError",
        "from typer import _click",
        "from rich._loop import loop_last",
        "import typer\nE = typer._click.UsageError",
        "import scipy.interpolate as si\nf = si._bsplines.BSpline",
        "import importlib\nm = importlib.import_module('matplotlib._path')",
        "m = __import__('numpy._core')",
    ],
)
def test_the_check_finds_private_imports(source):
    assert private_imports(source)


@pytest.mark.parametrize(
    "source",
    [
        "import typer\nE = next(c for c in typer.BadParameter.__mro__ if c.__name__ == 'X')",
        "from nurbscli._internal import x\nfrom . import _private",
        "import numpy as np\nv = np.__version__\nnp.linalg.norm",
        "import _thread\nfrom collections import _chain",  # the standard library's own
        "import scipy\nclass A:\n    def f(self):\n        return self._cache",
    ],
)
def test_the_check_allows_public_and_own_names(source):
    assert private_imports(source) == []


@pytest.mark.floor
def test_no_private_imports_from_dependencies():
    files = sorted(PACKAGE.rglob("*.py"))
    assert len(files) > 10
    found = [
        hit
        for path in files
        for hit in private_imports(path.read_text(encoding="utf-8"), str(path.relative_to(ROOT)))
    ]
    assert found == [], "private parts of dependencies used:\n" + "\n".join(found)


# -- the floors ----------------------------------------------------------------------
def declared_floors() -> dict[str, str]:
    project = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["project"]
    floors = {}
    for requirement in project["dependencies"]:
        match = re.fullmatch(r"([A-Za-z0-9_.-]+)\s*>=\s*([0-9][0-9A-Za-z.]*)", requirement.strip())
        assert match, f"{requirement!r}: expected NAME>=FLOOR"
        floors[match[1].lower()] = match[2]
    return floors


def floor_pins() -> dict[str, str]:
    pins = {}
    for line in FLOOR_REQUIREMENTS.read_text(encoding="utf-8").splitlines():
        line = line.split("#", 1)[0].strip()
        if line:
            name, _, version = line.partition("==")
            assert version, f"{line!r}: the floor environment pins exact versions"
            pins[name.strip().lower()] = version.strip()
    return pins


def test_floor_environment_pins_exactly_the_declared_floors():
    floors, pins = declared_floors(), floor_pins()
    assert {"numpy", "scipy", "typer", "pyyaml", "matplotlib", "rich"} <= set(floors)
    for name, version in floors.items():
        assert pins.get(name) == version, (
            f"{name}: pyproject says >={version}, the floor env pins {pins.get(name)}"
        )


@pytest.mark.floor
def test_installed_versions_meet_the_floors():
    from importlib.metadata import version

    def key(v: str) -> tuple[int, ...]:
        return tuple(int(p) for p in re.findall(r"\d+", v)[:3])

    for name, floor in declared_floors().items():
        assert key(version(name)) >= key(floor), (name, version(name), floor)


@pytest.mark.floor
def test_the_rich_api_the_project_uses():
    """rich is declared for its progress bars and tables: these must work at its floor."""
    from rich.console import Console
    from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn
    from rich.table import Table

    buffer = io.StringIO()
    console = Console(file=buffer, width=80, color_system=None, force_terminal=False)
    table = Table(title="joints")
    table.add_column("joint")
    table.add_column("vmax", justify="right")
    table.add_row("q1", "90 deg/s")
    console.print(table)
    assert "joints" in buffer.getvalue() and "90 deg/s" in buffer.getvalue()

    columns = (TextColumn("{task.description}"), BarColumn(), TimeRemainingColumn())
    with Progress(*columns, console=console, transient=True) as progress:
        task = progress.add_task("interpolate", total=10)
        for _ in range(10):
            progress.advance(task)
        assert progress.tasks[0].finished
