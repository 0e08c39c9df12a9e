"""YAML reading with ``yaml.safe_load`` only, and a guard against alias bombs."""

from __future__ import annotations

import yaml

from nurbscli.errors import InputError, warn

# Largest number of nodes a YAML document may expand to (alias bombs).
YAML_MAX_NODES = 2_000_000

# Deepest YAML nesting accepted: every project file is a few levels deep;
# libyaml parses any depth, and deeper documents are hostile or broken.
YAML_MAX_DEPTH = 64

FLOAT_MAX = 1.7976931348623157e308  # the largest float: an int above it cannot convert


def _children(node) -> list:
    if isinstance(node, dict):
        return [*node.keys(), *node.values()]
    return list(node)


def _check_size(doc, name: str) -> None:
    # Aliases make shared references, so a "billion laughs" document is small
    # in memory but huge once expanded. Compute the expanded size (every leaf
    # and container counts, shared ones once per reference) bottom-up with one
    # visit per distinct container: linear in the parsed document, not in its
    # expansion. A container reached again while inside itself is a recursive
    # alias, whose expansion is infinite.
    def too_big() -> InputError:
        return InputError(
            f"the document expands to more than {YAML_MAX_NODES} nodes (alias bomb?)",
            expected="a plain YAML document",
            file=name,
        )

    containers = dict | list | tuple
    if not isinstance(doc, containers):
        return
    sizes: dict[int, int] = {}
    open_ids: set[int] = set()
    stack: list[tuple[object, bool, int]] = [(doc, False, 1)]
    while stack:
        node, leaving, depth = stack.pop()
        nid = id(node)
        if leaving:
            open_ids.discard(nid)
            total = 1 + sum(
                sizes[id(c)] if isinstance(c, containers) else 1 for c in _children(node)
            )
            if total > YAML_MAX_NODES:
                raise too_big()
            sizes[nid] = total
            continue
        if nid in sizes:
            continue
        if nid in open_ids:
            raise InputError(
                "a recursive alias makes the document infinite",
                expected="a plain YAML document",
                file=name,
            )
        if depth > YAML_MAX_DEPTH:
            raise InputError(
                f"YAML nested too deeply (over {YAML_MAX_DEPTH} levels)",
                expected="a plain YAML document",
                file=name,
            )
        open_ids.add(nid)
        stack.append((node, True, depth))
        stack.extend(
            (c, False, depth + 1)
            for c in _children(node)
            if isinstance(c, containers) and id(c) not in sizes
        )


def _safe_load(text: str):
    """``yaml.safe_load``, through libyaml's safe loader when PyYAML has it.

    ``CSafeLoader`` is safe_load's C implementation (the same SafeConstructor:
    no ``!!python`` tags); curve files of thousands of points load ~20x faster.
    """
    loader = getattr(yaml, "CSafeLoader", None)
    if loader is None:
        return yaml.safe_load(text)
    return yaml.load(text, Loader=loader)  # noqa: S506 - a safe loader


def _safe_compose_load(text: str):
    """``yaml.safe_load`` that also returns the composed node tree (its marks give
    the lines): the same loader, the same values, the same errors, one parse."""
    loader_class = getattr(yaml, "CSafeLoader", yaml.SafeLoader)
    loader = loader_class(text)
    try:
        node = loader.get_single_node()
        doc = None if node is None else loader.construct_document(node)
    finally:
        loader.dispose()
    return doc, node


def safe_dump(doc) -> str:
    """``yaml.safe_dump`` (through libyaml's safe dumper when available)."""
    dumper = getattr(yaml, "CSafeDumper", yaml.SafeDumper)
    return yaml.dump(doc, Dumper=dumper, default_flow_style=None, sort_keys=False, width=120)


def load_yaml(text: str, name: str):
    """Parse YAML safely; errors become one-line InputErrors with the line."""
    return _load(text, name, _safe_load)


def load_yaml_node(text: str, name: str):
    """:func:`load_yaml`, and the document's composed node tree (for lines), in one parse."""
    return _load(text, name, _safe_compose_load)


def _load(text: str, name: str, parse):
    try:
        result = parse(text)
    except yaml.constructor.ConstructorError as exc:
        line = exc.problem_mark.line + 1 if exc.problem_mark else None
        problem = exc.problem or "cannot construct a value"
        if "constructor for the tag" in problem:
            raise InputError(
                f"YAML tag not allowed: {problem}",
                expected="plain YAML without !!python tags",
                file=name,
                line=line,
            ) from None
        raise InputError(
            f"malformed YAML: {problem}", expected="valid YAML", file=name, line=line
        ) from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        line = mark.line + 1 if mark else None
        problem = getattr(exc, "problem", None) or getattr(exc, "reason", None) or "malformed YAML"
        raise InputError(
            f"malformed YAML: {problem}", expected="valid YAML", file=name, line=line
        ) from None
    except RecursionError:
        raise InputError(
            "YAML nested too deeply", expected="a plain YAML document", file=name
        ) from None
    except (
        ValueError,
        OverflowError,
    ) as exc:  # a scalar the resolver accepted but cannot convert (2001-13-45)
        reason = str(exc).split(";")[0]  # not python's advice on set_int_max_str_digits
        raise InputError(
            f"malformed YAML value: {reason}", expected="valid YAML", file=name
        ) from None
    doc = result[0] if parse is _safe_compose_load else result
    _check_size(doc, name)
    check_numbers(doc, name, text)
    return result


def check_numbers(doc, name: str, text: str) -> None:
    """Refuse an integer beyond the float range (YAML and JSON read ``1000...0`` as an
    int, which every later ``float()`` overflows), at its line."""
    seen: set[int] = set()
    stack = [doc]
    while stack:
        node = stack.pop()
        if isinstance(node, dict | list | tuple):
            if id(node) not in seen:
                seen.add(id(node))
                stack.extend(_children(node))
        elif isinstance(node, int) and not isinstance(node, bool) and abs(node) > FLOAT_MAX:
            digits = str(abs(node))
            at = text.find(digits)
            raise InputError(
                f"the number {digits[:12]}... ({len(digits)} digits) is beyond the float range",
                expected="numbers between -1e308 and 1e308",
                file=name,
                line=text.count("\n", 0, at) + 1 if at >= 0 else None,
            )


def _top_mapping(text: str):
    """The document's top-level mapping node (composed, no values constructed), or None."""
    loader = getattr(yaml, "CSafeLoader", yaml.SafeLoader)
    try:
        node = yaml.compose(text, Loader=loader)  # noqa: S506 - nodes only, a safe loader
    except (yaml.YAMLError, RecursionError, ValueError):
        return None
    return node if isinstance(node, yaml.MappingNode) else None


def key_lines(text: str) -> tuple[dict[str, int], list[tuple[str, int, int]]]:
    """Line (1-based) of each top-level key of a YAML mapping document, for
    messages, and the keys written twice as (key, first line, later line).

    Composes the node tree only (no values are constructed); empty when the
    document is not a mapping or does not parse (the loader reports that).
    """
    node = _top_mapping(text)
    if node is None:
        return {}, []
    lines: dict[str, int] = {}
    twice = []
    for key, _ in node.value:
        if isinstance(key, yaml.ScalarNode):
            line = key.start_mark.line + 1
            if key.value in lines:
                twice.append((str(key.value), lines[key.value], line))
            lines.setdefault(str(key.value), line)
    return lines, twice


def sequence_item_lines(node, key: str) -> list[int]:
    """Line (1-based) of each item of the top-level sequence ``key`` of a composed
    document (:func:`load_yaml_node`); [] when there is none."""
    if not isinstance(node, yaml.MappingNode):
        return []
    lines: list[int] = []
    for k, v in node.value:  # a key given twice: YAML keeps the last one
        if isinstance(k, yaml.ScalarNode) and k.value == key:
            seq = isinstance(v, yaml.SequenceNode)
            lines = [item.start_mark.line + 1 for item in v.value] if seq else []
    return lines


def item_lines(text: str, key: str) -> list[int]:
    """Line (1-based) of each item of the top-level sequence ``key``, for
    messages; [] when there is none. Composes nodes only: call it on failure."""
    return sequence_item_lines(_top_mapping(text), key)


def _unknown_keys(doc: dict, known: set[str]):
    """(key, its repr shortened for a message, the nearest known key or None)
    of each key of ``doc`` not in ``known``."""
    import difflib

    for key in doc:
        if key not in known:
            near = difflib.get_close_matches(str(key), sorted(known), n=1)
            shown = repr(key) if len(repr(key)) <= 60 else f"{repr(key)[:57]}..."
            yield key, shown, near[0] if near else None


def check_keys(
    doc: dict, known: set[str], name: str, what: str = "key", lines: dict | None = None
) -> None:
    """Warn about unknown keys (newer formats may add some) and go on; suggest a near miss."""
    for key, shown, near in _unknown_keys(doc, known):
        hint = f" (did you mean {near!r}?)" if near else ""
        line = (lines or {}).get(str(key))
        where = f"{name}:{line}" if line else name
        warn(f"{where}: unknown {what} {shown} ignored{hint}")


def reject_unknown_keys(
    doc: dict, known: set[str], name: str, lines: dict | None = None, kind: str = "job file"
) -> None:
    """An InputError (exit 2) at the first unknown key, at its line, with a near miss
    suggested: where a misspelt key would drop a limit silently (job files)."""
    for key, shown, near in _unknown_keys(doc, known):
        hint = f" (did you mean {near!r}?)" if near else ""
        expected = (
            f"{near!r} or another key of a {kind}"
            if near
            else f"a key of a {kind}: " + ", ".join(sorted(known))
        )
        raise InputError(
            f"unknown key {shown}{hint}",
            expected=expected,
            file=name,
            line=(lines or {}).get(str(key)),
        )


_FILE_KINDS = {
    "waypoint": ("points", "nurbs fit"),
    "curve": ("control_points", "nurbs interpolate"),
    "job": ("waypoints", "nurbs run"),
    "robot": ("joints", "--robot"),
}


def describe_document(doc, expected: str) -> str:
    """What a document that is not the expected kind of file looks like, for messages."""
    if doc is None:
        return "the file is empty"
    if isinstance(doc, dict):
        for kind, (key, use) in _FILE_KINDS.items():
            if kind != expected and key in doc:
                fix = (
                    " (run 'nurbs fit' on it first)"
                    if kind == "waypoint" and expected == "curve"
                    else ""
                )
                return f"this is a {kind} file, for {use}, not a {expected} file{fix}"
        return f"this is not a {expected} file"
    shape = {str: "plain text", list: "a list", int: "a number", float: "a number"}.get(
        type(doc), "not a mapping"
    )
    return f"the document is {shape}, not a {expected} file"


def require_kind(doc, expected: str, name: str, what: str) -> dict:
    """The document as a mapping of the expected kind of file, or an InputError saying what it is."""
    own_key = _FILE_KINDS[expected][0]
    other = (
        isinstance(doc, dict)
        and own_key not in doc
        and any(k in doc for k, _ in _FILE_KINDS.values())
    )
    if not isinstance(doc, dict) or other:
        raise InputError(describe_document(doc, expected), expected=what, file=name)
    return doc
