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


def _texts(values: np.ndarray, yaml_style: bool) -> list[str]:
    """Each number's text: ``repr``; for YAML ``1e-05`` is ``1.0e-05`` (PyYAML's float)."""
    texts = list(map(repr, values.ravel().tolist()))
    if yaml_style and values.dtype.kind == "f":
        texts = [t if "." in t or "e" not in t else t.replace("e", ".0e", 1) for t in texts]
    return texts


def _flow(prefix: str, texts: list[str]) -> str:
    """``prefix[a, b, ...]`` wrapped as libyaml wraps a flow sequence."""
    if not texts:
        return prefix + "[]"
    lines = []
    line = prefix + "[" + texts[0]
    column = len(line)
    for t in texts[1:]:
        if column + 1 > YAML_WIDTH:  # the comma is written, then the column is tested
            lines.append(line + ",")
            line = YAML_INDENT + t
            column = len(line)
        else:
            line += ", " + t
            column += 2 + len(t)
    lines.append(line + "]")
    return "\n".join(lines)


def _yaml_array(key: str, value: np.ndarray) -> str:
    texts = _texts(value, True)
    if value.ndim == 1:
        return _flow(f"{key}: ", texts) + "\n"
    n = value.shape[1]
    rows = [texts[i : i + n] for i in range(0, len(texts), n)] if n else [[]] * len(value)
    if not rows:
        return f"{key}: []\n"
    return f"{key}:\n" + "".join(_flow("- ", row) + "\n" for row in rows)


def yaml_text(doc: dict) -> str:
    """``safe_dump(doc)`` of a mapping with at least one array, the arrays in bulk.

    The library dumps the document with a marker in place of each array (a
    list of a list, so the top mapping stays in block style, as with the
    arrays); each marker's lines are then replaced by the array's text.
    """
    arrays = {str(k): v for k, v in doc.items() if _bulk(v)}
    markers = {k: f"nurbs-bulk-{i}" for i, k in enumerate(arrays)}
    text = safe_dump({k: [[markers[str(k)]]] if str(k) in arrays else v for k, v in doc.items()})
    for key, value in arrays.items():
        marker = f"{key}:\n- [{markers[key]}]\n"
        assert text.count(marker) == 1, "a bulk array's marker must appear once"
        text = text.replace(marker, _yaml_array(key, value))
    return text


def _json_value(value) -> str:
    """A top-level value's JSON at indent 1 (its items at two spaces)."""
    if not _bulk(value):
        return json.dumps(value, indent=1).replace("\n", "\n ")
    texts = _texts(value, False)
    if value.ndim == 1:
        return "[\n  " + ",\n  ".join(texts) + "\n ]" if texts else "[]"
    n = value.shape[1]
    if len(value) == 0:
        return "[]"
    if n == 0:
        return "[\n  " + ",\n  ".join(["[]"] * len(value)) + "\n ]"
    inner = ",\n   "
    rows = [inner.join(texts[i : i + n]) for i in range(0, len(texts), n)]
    return "[\n  [\n   " + "\n  ],\n  [\n   ".join(rows) + "\n  ]\n ]"


def json_text(doc: dict) -> str:
    """``json.dumps(doc, indent=1) + "\\n"``, with numeric arrays in bulk."""
    if not doc:
        return "{}\n"
    items = [f"{json.dumps(str(k))}: {_json_value(v)}" for k, v in doc.items()]
    return "{\n " + ",\n ".join(items) + "\n}\n"
