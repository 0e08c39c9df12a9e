"""Run the golden corpus in-process and describe what it produced (see corpus.py)."""

from __future__ import annotations

import hashlib
import io
import json
import os
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]
GOLDEN = Path(__file__).resolve().parent / "golden.json"
FINGERPRINT_ROWS = 24
NUMERIC_RTOL = 1e-9  # a last-bit difference of another CPU's libm, not a change
NUMERIC_ATOL = 1e-12
PNG_SHARE_TOL = 0.02  # share of non-white pixels, absolute: text rendering varies a little


class _Stream(io.TextIOWrapper):
    def __init__(self) -> None:
        super().__init__(io.BytesIO(), encoding="utf-8", write_through=True)

    def text(self) -> str:
        self.flush()
        return self.buffer.getvalue().decode("utf-8")


def run_case(case, tmp: Path) -> dict:
    """Run one case from the repository root; returns its record."""
    from nurbscli.cli.main import main

    argv = [a.replace("{tmp}", str(tmp)) for a in case.argv]
    before = _files(tmp)
    old = sys.stdin, sys.stdout, sys.stderr
    out, err = _Stream(), _Stream()
    data = (ROOT / case.stdin).read_bytes() if case.stdin else b""
    sys.stdin = io.TextIOWrapper(io.BytesIO(data), encoding="utf-8")
    sys.stdout, sys.stderr = out, err
    cwd = os.getcwd()
    os.chdir(ROOT)
    try:
        try:
            main(argv)
            code = 0
        except SystemExit as exc:
            code = 0 if exc.code is None else int(exc.code)
    finally:
        os.chdir(cwd)
        sys.stdin, sys.stdout, sys.stderr = old
    new = sorted(set(_files(tmp)) - set(before))
    return {
        "exit": code,
        "stdout": describe_text(out.text(), tmp),
        "stderr": err.text().replace(str(tmp), "{tmp}"),
        "files": {str(p.relative_to(tmp)): describe_file(p, tmp) for p in new},
    }


def _files(tmp: Path) -> list[Path]:
    return [p for p in tmp.rglob("*") if p.is_file()]


def describe_text(text: str, tmp: Path) -> dict:
    text = text.replace(str(tmp), "{tmp}")
    lines = text.splitlines()
    meta = [line for line in lines if line.startswith("#")]
    body = [line for line in lines if not line.startswith("#")]
    record = {"sha256": hashlib.sha256(text.encode()).hexdigest(), "lines": len(lines)}
    if len(lines) <= 40:
        record["text"] = text
        return record
    record["meta"] = meta
    record["head"] = body[:1]
    rows = body[1:]
    pick = np.unique(np.linspace(0, len(rows) - 1, FINGERPRINT_ROWS).astype(int)) if rows else []
    record["rows"] = [rows[i] for i in pick]
    record["column_sums"] = _column_sums(rows)
    return record


def _column_sums(rows: list[str]) -> list[float] | None:
    try:
        table = np.array([[float(c) for c in r.split(",")] for r in rows if r.strip()])
    except ValueError:
        return None
    return table.sum(axis=0).tolist() if table.ndim == 2 else None


def describe_file(path: Path, tmp: Path) -> dict:
    if path.suffix == ".npz":
        return describe_npz(path, tmp)
    if path.suffix == ".png":
        import matplotlib.image as mpimg

        img = mpimg.imread(path)
        ink = float(np.mean(np.any(img[..., :3] < 0.98, axis=-1)))
        return {"png": [int(img.shape[1]), int(img.shape[0])], "ink": round(ink, 4)}
    return describe_text(path.read_text(encoding="utf-8"), tmp)


def describe_npz(path: Path, tmp: Path) -> dict:
    """An npz of setpoints by its arrays: a SHA-256 of their names, values and
    metadata (the scratch folder written ``{tmp}``), and a fingerprint: the
    names (in order), the metadata, the row count, per-array sums and
    FINGERPRINT_ROWS evenly spaced rows (every array but 'metadata' is (N,))."""
    with np.load(path, allow_pickle=False) as z:
        arrays = {k: z[k] for k in z.files}
    meta = arrays.pop("metadata", None)
    meta = None if meta is None else str(meta[()]).replace(str(tmp), "{tmp}")
    names = list(arrays)
    table = np.column_stack([arrays[k] for k in names]) if names else np.zeros((0, 0))
    digest = hashlib.sha256(json.dumps([names, meta]).encode() + table.tobytes())
    pick = np.unique(np.linspace(0, len(table) - 1, FINGERPRINT_ROWS).astype(int))
    return {
        "sha256": digest.hexdigest(),
        "npz": names,
        "metadata": meta,
        "rows": len(table),
        "column_sums": table.sum(axis=0).tolist(),
        "sample": table[pick].tolist() if len(table) else [],
    }


def run_corpus(tmp: Path) -> dict:
    from corpus import CASES  # noqa: PLC0415 - beside this file

    return {case.name: run_case(case, tmp) for case in CASES}


def compare(expected: dict, actual: dict, where: str = "") -> list[str]:
    """Differences between two records, as readable lines (empty: the same)."""
    problems: list[str] = []
    for key in sorted(set(expected) | set(actual)):
        here = f"{where}.{key}" if where else key
        if key not in actual or key not in expected:
            problems.append(f"{here}: only in {'golden' if key in expected else 'this run'}")
            continue
        e, a = expected[key], actual[key]
        if isinstance(e, dict) and "sha256" in e and isinstance(a, dict):
            if e["sha256"] != a.get("sha256"):
                problems += _near(e, a, here)
        elif isinstance(e, dict) and "png" in e:
            if e["png"] != a.get("png") or abs(e["ink"] - a.get("ink", -1)) > PNG_SHARE_TOL:
                problems.append(f"{here}: picture {e} != {a}")
        elif isinstance(e, dict) and isinstance(a, dict):
            problems += compare(e, a, here)
        elif e != a:
            problems.append(f"{here}: {json.dumps(e)[:300]} != {json.dumps(a)[:300]}")
    return problems


def _near(e: dict, a: dict, here: str) -> list[str]:
    """Texts that differ in bytes may still agree to NUMERIC_RTOL number by number."""
    if "npz" in e or "npz" in a:
        return _near_npz(e, a, here)
    if "text" in e or "text" in a:
        if not _numbers_close(e.get("text", ""), a.get("text", "")):
            return [f"{here}: text differs:\n--- golden\n{e.get('text')}\n--- now\n{a.get('text')}"]
        return []
    out = []
    for key in ("lines", "head"):
        if e.get(key) != a.get(key):
            out.append(f"{here}.{key}: {e.get(key)} != {a.get(key)}")
    for key in ("meta", "rows"):
        ev, av = e.get(key, []), a.get(key, [])
        if len(ev) != len(av) or not all(_numbers_close(x, y) for x, y in zip(ev, av, strict=True)):
            out.append(f"{here}.{key} differ: first {_first_diff(ev, av)}")
    es, as_ = e.get("column_sums"), a.get("column_sums")
    if (es is None) != (as_ is None) or (
        es is not None
        and (len(es) != len(as_) or not np.allclose(es, as_, rtol=NUMERIC_RTOL, atol=1e-9))
    ):
        out.append(f"{here}.column_sums differ")
    return out


def _near_npz(e: dict, a: dict, here: str) -> list[str]:
    """Two npz fingerprints that agree to NUMERIC_RTOL array by array."""
    out = [
        f"{here}.{key}: {e.get(key)} != {a.get(key)}"
        for key in ("npz", "rows")
        if e.get(key) != a.get(key)
    ]
    if not _numbers_close(e.get("metadata") or "", a.get("metadata") or ""):
        out.append(f"{here}.metadata differs")
    for key in ("column_sums", "sample"):
        ev, av = np.array(e.get(key, []), float), np.array(a.get(key, []), float)
        if ev.shape != av.shape or not np.allclose(
            ev, av, rtol=NUMERIC_RTOL, atol=NUMERIC_ATOL * 1e3
        ):
            out.append(f"{here}.{key} differ")
    return out


def _first_diff(ev: list, av: list) -> str:
    for x, y in zip(ev, av, strict=False):
        if not _numbers_close(x, y):
            return f"{x[:200]!r} vs {y[:200]!r}"
    return f"{len(ev)} vs {len(av)} items"


def _numbers_close(x: str, y: str) -> bool:
    import re

    pattern = r"-?\d+\.?\d*(?:[eE][-+]?\d+)?"
    if re.sub(pattern, "#", x) != re.sub(pattern, "#", y):
        return False
    xs = [float(v) for v in re.findall(pattern, x)]
    ys = [float(v) for v in re.findall(pattern, y)]
    return len(xs) == len(ys) and np.allclose(xs, ys, rtol=NUMERIC_RTOL, atol=NUMERIC_ATOL)
