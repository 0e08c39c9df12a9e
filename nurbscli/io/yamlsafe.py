"""YAML reading with ``yaml.safe_load`` only, and a guard against alias bombs."""

from __future__ import annotations

import yaml

from nurbscli.constants import YAML_MAX_NODES
from nurbscli.errors import InputError


def _check_size(doc, name: str) -> None:
    # Aliases make shared references; walking counts every visit, so a
    # "billion laughs" document is caught long before anything converts it.
    count = 0
    stack = [doc]
    while stack:
        node = stack.pop()
        count += 1
        if count > YAML_MAX_NODES:
            raise InputError(
                f"the document expands to more than {YAML_MAX_NODES} nodes (alias bomb?)",
                expected="a plain YAML document",
                file=name,
            )
        if isinstance(node, dict):
            stack.extend(node.keys())
            stack.extend(node.values())
        elif isinstance(node, list | tuple):
            stack.extend(node)


def load_yaml(text: str, name: str):
    """Parse YAML safely; errors become one-line InputErrors with the line."""
    try:
        doc = yaml.safe_load(text)
    except yaml.constructor.ConstructorError as exc:
        line = exc.problem_mark.line + 1 if exc.problem_mark else None
        raise InputError(
            f"YAML tag not allowed: {exc.problem}", expected="plain YAML without !!python tags", file=name, line=line
        ) from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        line = mark.line + 1 if mark else None
        problem = getattr(exc, "problem", None) or "malformed YAML"
        raise InputError(f"malformed YAML: {problem}", expected="valid YAML", file=name, line=line) from None
    _check_size(doc, name)
    return doc


def check_keys(doc: dict, known: set[str], name: str, what: str = "key") -> None:
    """Warn about unknown keys (newer formats may add some) and go on."""
    import sys

    for key in doc:
        if key not in known:
            print(f"warning: {name}: unknown {what} {key!r} ignored", file=sys.stderr)
