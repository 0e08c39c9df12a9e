"""The curve file's text, fast: YAML as ``yaml.safe_dump`` and JSON as ``json.dumps(indent=1)``
write it, byte for byte, without building a node per number.

A curve of 1e6 waypoints holds ~1e7 numbers; PyYAML's representer and
json's indenting encoder (pure Python) take a minute for them. Here the
numeric arrays of the document are formatted in bulk (``float.__repr__``,
the shortest exact form, through ``ndarray.tolist``) and laid out as the two
libraries lay them out: for YAML a flow sequence per leaf list, broken after
the comma past column 120 (libyaml's emitter), and a block sequence of flow
sequences for a table; for JSON one number per line. Every other value is
dumped by the library itself. ``tests/test_curvefile.py`` checks both against
the libraries on random documents.
"""

from __future__ import annotations

import json
import re
from bisect import bisect_right
from itertools import accumulate

import numpy as np

from nurbscli.io.yamlsafe import safe_dump

YAML_WIDTH = 120
"""``safe_dump``'s ``width``: a flow sequence breaks after a comma past this column."""

YAML_INDENT = "  "
"""The continuation indent of a wrapped flow sequence (libyaml's best indent)."""


def _bulk(value) -> bool:
    """A numeric array the bulk path writes: 1-D or 2-D, finite floats or ints."""
    return (
        isinstance(value, np.ndarray)
        and value.ndim in (1, 2)
        and value.dtype.kind in "fiu"
        and (value.dtype.kind != "f" or bool(np.isfinite(value).all()))
    )


_NO_POINT_EXPONENT = re.compile(r"(?<![\d.])(-?\d+)e")
"""A number written without a point before its exponent (``1e-05``): YAML 1.1 reads
it as a string, so PyYAML writes ``1.0e-05``."""


def _dumps(values: np.ndarray) -> str:
    """``json.dumps(values.tolist())``: ``float.__repr__``, the shortest exact form, at C
    speed; an array of one repeated value is formatted once."""
    flat = values.ravel()
    if (
        values.ndim == 1
        and flat.size > 1
        and bool((flat == flat[0]).all())
        and flat.dtype.kind == "f"
    ):
        same = json.dumps(flat[:1].tolist())[1:-1]  # equal, hence one text (-0.0 == 0.0 aside)
        if np.signbit(flat).any() == np.signbit(flat).all():
            return "[" + ", ".join([same] * flat.size) + "]"
    return json.dumps(values.tolist())


def _joined_all(arrays: list[np.ndarray], yaml_style: bool) -> list[str]:
    """Each array's numbers as ``json.dumps(tolist())`` writes them, nested as the array
    is; for YAML, ``1e-05`` as ``1.0e-05``. In this process (no fork in a
    process that holds numpy's threads)."""
    texts = [_dumps(a) for a in arrays]
    if yaml_style:
        texts = [
            _NO_POINT_EXPONENT.sub(r"\1.0e", t) if a.dtype.kind == "f" and "e" in t else t
            for a, t in zip(arrays, texts, strict=True)
        ]
    return texts


def _flow(prefix: str, texts: list[str]) -> str:
    """``prefix[a, b, ...]`` wrapped as libyaml wraps a flow sequence: after each comma,
    a new line (indented) when the column is past YAML_WIDTH."""
    if not texts:
        return prefix + "[]"
    ends = list(accumulate(len(t) + 2 for t in texts))  # ends[j]: after ", " + texts[j]
    lines, start, column = [], 0, len(prefix) + 1  # the first line's "prefix["
    while start < len(texts):
        # the line's column after item j is column - 2 + ends[j] - ends[start - 1];
        # it goes on while that plus the comma stays within YAML_WIDTH
        base = ends[start - 1] if start else 0
        stop = bisect_right(ends, YAML_WIDTH + 1 - column + base, lo=start) + 1
        stop = min(stop, len(texts))
        lines.append((prefix + "[" if start == 0 else YAML_INDENT) + ", ".join(texts[start:stop]))
        start, column = stop, len(YAML_INDENT)
    return ",\n".join(lines) + "]"


def _yaml_array(key: str, value: np.ndarray, text: str) -> str:
    if value.ndim == 1:
        inner = text[1:-1]
        return _flow(f"{key}: ", inner.split(", ") if inner else []) + "\n"
    if len(value) == 0:
        return f"{key}: []\n"
    rows = text[2:-2]  # "a, b, c], [d, e, f"
    lines = rows.split("], [") if value.shape[1] else [""] * len(value)
    if max(map(len, lines)) + 3 <= YAML_WIDTH:  # no row reaches the wrapping column
        return f"{key}:\n- [" + "]\n- [".join(lines) + "]\n"
    return f"{key}:\n" + "".join(
        _flow("- ", line.split(", ") if line else []) + "\n" for line in lines
    )


def yaml_text(doc: dict) -> str:
    """``safe_dump(doc)`` of a mapping with at least one array, the arrays in bulk.

    The library dumps the document with a marker in place of each array (a
    list of a list, so the top mapping stays in block style, as with the
    arrays); each marker's lines are then replaced by the array's text.
    """
    arrays = {str(k): v for k, v in doc.items() if _bulk(v)}
    texts = dict(zip(arrays, _joined_all(list(arrays.values()), True), strict=True))
    markers = {k: f"nurbs-bulk-{i}" for i, k in enumerate(arrays)}
    text = safe_dump({k: [[markers[str(k)]]] if str(k) in arrays else v for k, v in doc.items()})
    for key, value in arrays.items():
        marker = f"{key}:\n- [{markers[key]}]\n"
        assert text.count(marker) == 1, "a bulk array's marker must appear once"
        text = text.replace(marker, _yaml_array(key, value, texts[key]))
    return text


def _json_value(value, text: str | None) -> str:
    """A top-level value's JSON at indent 1 (its items at two spaces)."""
    if text is None:
        return json.dumps(value, indent=1).replace("\n", "\n ")
    if value.size == 0:
        if value.ndim == 1 or len(value) == 0:
            return "[]"
        return "[\n  " + ",\n  ".join(["[]"] * len(value)) + "\n ]"
    if value.ndim == 1:
        return "[\n  " + text[1:-1].replace(", ", ",\n  ") + "\n ]"
    rows = text[2:-2].replace(", ", ",\n   ").replace("],\n   [", "\n  ],\n  [\n   ")
    return "[\n  [\n   " + rows + "\n  ]\n ]"


def json_text(doc: dict) -> str:
    """``json.dumps(doc, indent=1) + "\\n"``, with numeric arrays in bulk."""
    if not doc:
        return "{}\n"
    arrays = {str(k): v for k, v in doc.items() if _bulk(v)}
    texts = dict(zip(arrays, _joined_all(list(arrays.values()), False), strict=True))
    items = [f"{json.dumps(str(k))}: {_json_value(v, texts.get(str(k)))}" for k, v in doc.items()]
    return "{\n " + ",\n ".join(items) + "\n}\n"
