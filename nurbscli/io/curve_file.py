"""Curve files: ``format: nurbs-curve/1`` (or ``/2`` for a taught program), YAML by
default, JSON for ``.json``.

Format 1 is written exactly as before; format 2 (spec section 2) adds the
keys of :mod:`nurbscli.io.curve_program`, only for a program with stops,
dwells, feeds, blends or an approximating fit. Either format read has its
knot vector normalized to [0, 1] (an affine change of parameter: the same
curve), and every parameter in it (waypoints, stops, feeds) maps with it.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from nurbscli.constants import MAX_COORDINATE, MAX_WEIGHT_RATIO, MIN_KNOT_SPAN, MIN_PATH_LENGTH
from nurbscli.curve.fitting import Fit
from nurbscli.curve.nurbs import NurbsCurve
from nurbscli.errors import InputError, key_label
from nurbscli.io.atomic import read_text, write_text
from nurbscli.io.curve_program import (
    NOT_YET,
    PROGRAM_KEYS,
    needs_program_format,
    program_keys,
    read_program_keys,
)
from nurbscli.io.curve_text import json_text, yaml_text
from nurbscli.io.yamlsafe import check_keys, check_numbers, load_yaml, require_kind
from nurbscli.modes import EndCondition, Parametrization
from nurbscli.units import parse_unit

CURVE_FORMAT = "nurbs-curve/1"
PROGRAM_FORMAT = "nurbs-curve/2"
_KEYS = {
    "format",
    "units",
    "degree",
    "knots",
    "control_points",
    "weights",
    "waypoints",
    "waypoint_params",
    "parametrization",
    "end",
    "name",
}


def curve_document(fit: Fit) -> dict:
    """The file's content as plain Python (floats keep all 17 digits)."""
    return {k: v.tolist() if isinstance(v, np.ndarray) else v for k, v in _document(fit).items()}


def _document(fit: Fit) -> dict:
    """The file's content, its numeric arrays as numpy arrays (formatted in bulk)."""
    c = fit.curve
    program = needs_program_format(fit)
    doc = {
        "format": PROGRAM_FORMAT if program else CURVE_FORMAT,
        "units": "m",
        "degree": c.degree,
        "knots": c.knots,
        "control_points": c.control_points,
        "weights": c.weights,
        "waypoints": np.asarray(fit.waypoints, dtype=float).reshape(-1, 3),
        "waypoint_params": np.asarray(fit.params, dtype=float),
        "parametrization": Parametrization.parse(fit.parametrization, "parametrization").value,
        "end": EndCondition.parse(fit.end, "end").value,
        **({"name": fit.name} if fit.name else {}),
    }
    return {**doc, **program_keys(fit)} if program else doc


def dump_curve(fit: Fit, as_json: bool = False) -> str:
    doc = _document(fit)
    return json_text(doc) if as_json else yaml_text(doc)


def write_curve(fit: Fit, path: str | None) -> None:
    """Write a curve file atomically (stdout for ``-``/None, as YAML)."""
    as_json = path is not None and str(path).lower().endswith(".json")
    write_text(path, dump_curve(fit, as_json))


def load_curve(path: str) -> Fit:
    """Read and validate a curve file; errors name the file."""
    text, name = read_text(path)
    if Path(str(path)).suffix.lower() == ".json":
        try:
            doc = json.loads(text)
        except json.JSONDecodeError as exc:
            raise InputError(
                f"malformed JSON: {exc.msg}", expected="valid JSON", file=name, line=exc.lineno
            ) from None
        except RecursionError:
            raise InputError("JSON nested too deeply", expected="a curve file", file=name) from None
        except ValueError as exc:  # an integer of more than 4,300 digits
            reason = str(exc).split(";")[0]
            raise InputError(
                f"malformed JSON: {reason}", expected="valid JSON", file=name
            ) from None
        check_numbers(doc, name, text)
    else:
        doc = load_yaml(text, name)
    fit = curve_from_document(doc, name)
    check_curve_values(fit.curve, name)  # a document may hold any float; a path may not
    return fit


def curve_from_document(doc, name: str) -> Fit:
    doc = require_kind(doc, "curve", name, "a mapping with degree, knots, control_points")
    fmt = doc.get("format", CURVE_FORMAT)
    if fmt not in (CURVE_FORMAT, PROGRAM_FORMAT):
        raise InputError(
            f"format {fmt!r}", expected=f"{CURVE_FORMAT} or {PROGRAM_FORMAT}", file=name
        )
    program = fmt == PROGRAM_FORMAT
    if program:
        unknown = sorted(str(k) for k in doc if k not in _KEYS | set(PROGRAM_KEYS) | set(NOT_YET))
        if unknown:
            raise InputError(
                f"unknown key {unknown[0]!r} in a {PROGRAM_FORMAT} file",
                expected="the keys of nurbs-curve/2 only (its stops and feeds change the motion)",
                file=name,
            )
    else:
        check_keys(doc, _KEYS, name)
    for key in ("degree", "knots", "control_points"):
        if key not in doc:
            raise InputError(
                f"missing key {key!r}", expected="degree, knots and control_points", file=name
            )
    curve, waypoints, params = _curve_arrays(doc, name)
    try:
        parametrization = Parametrization.parse(
            doc.get("parametrization", "chord"), "parametrization"
        )
        end = EndCondition.parse(doc.get("end", "natural"), "end")
    except InputError as exc:
        raise exc.labelled(key_label, file=name) from None
    label = doc.get("name")
    lo, hi = curve.domain
    to_unit = (
        (lambda u: u) if (lo, hi) == (0.0, 1.0) else (lambda u: (np.asarray(u) - lo) / (hi - lo))
    )
    extra = read_program_keys(doc, curve, name, len(waypoints), to_unit) if program else {}
    return Fit(
        curve=_normalized(curve),
        waypoints=waypoints,
        params=np.asarray(to_unit(params), dtype=float),
        parametrization=parametrization,
        end=end,
        name=label if isinstance(label, str) and label else None,
        **extra,
    )


def _curve_arrays(doc: dict, name: str):
    """The NURBS, the waypoints [m] and their parameters of a curve document."""
    try:
        scale = parse_unit(doc.get("units", "m"), "length", what="units")
        cps = np.asarray(doc["control_points"], dtype=float) * scale
        weights = doc.get("weights")
        if weights is None:
            weights = np.ones(len(cps))
        curve = NurbsCurve(
            degree=doc["degree"], knots=doc["knots"], control_points=cps, weights=weights
        )
        wps = doc.get("waypoints")
        waypoints = (
            np.zeros((0, 3)) if wps is None else np.asarray(wps, dtype=float).reshape(-1, 3) * scale
        )
        params = doc.get("waypoint_params")
        params = np.zeros(0) if params is None else np.asarray(params, dtype=float).ravel()
    except InputError as exc:
        raise exc.located(file=name) from None
    except (TypeError, ValueError) as exc:
        raise InputError(
            f"malformed curve data: {exc}", expected="numeric arrays", file=name
        ) from None
    if len(params) != len(waypoints):
        raise InputError(
            f"{len(params)} waypoint_params for {len(waypoints)} waypoints",
            expected="one each",
            file=name,
        )
    if not (np.all(np.isfinite(waypoints)) and np.all(np.isfinite(params))):
        raise InputError(
            "waypoints or waypoint_params not finite", expected="finite numbers", file=name
        )
    return curve, waypoints, params


def check_curve_values(curve: NurbsCurve, name: str) -> None:
    """Refuse what would break the numerics: control points beyond MAX_COORDINATE,
    weights spanning more than MAX_WEIGHT_RATIO, knot spans of round-off size,
    and a curve of no length (its control polygon shorter than MIN_PATH_LENGTH)."""
    cps, w = curve.control_points, curve.weights
    far = np.abs(cps).max(axis=1)
    if far.max() > MAX_COORDINATE:
        i = int(np.argmax(far))
        raise InputError(
            f"control_points[{i}] = {_plain(cps[i])} m is too far out",
            expected="coordinates within 1000 km (1e6 m)",
            file=name,
        )
    if w.max() / w.min() > MAX_WEIGHT_RATIO:
        raise InputError(
            f"weights from {float(w.min()):g} to {float(w.max()):g} span a ratio of "
            f"{float(w.max() / w.min()):.3g}",
            expected=f"a largest / smallest weight of at most {MAX_WEIGHT_RATIO:.0f}",
            file=name,
        )
    lo, hi = curve.domain
    spans = np.diff(curve.knots)
    short = np.flatnonzero((spans > 0) & (spans < MIN_KNOT_SPAN * (hi - lo)))
    if short.size:
        i = int(short[0])
        raise InputError(
            f"knots[{i + 1}] - knots[{i}] = {float(spans[i]):g} is round-off, not a knot span",
            expected=f"nonzero knot spans of at least {MIN_KNOT_SPAN:g} of the domain "
            "(or a repeated knot)",
            file=name,
        )
    polygon = float(np.linalg.norm(np.diff(cps, axis=0), axis=1).sum())
    if polygon < MIN_PATH_LENGTH:
        raise InputError(
            f"the curve has no length (its control points span {polygon:g} m)",
            expected=f"a curve at least {MIN_PATH_LENGTH:g} m long",
            file=name,
        )


def _plain(values) -> str:
    return "[" + ", ".join(f"{float(v):g}" for v in values) + "]"


def _normalized(curve: NurbsCurve) -> NurbsCurve:
    """The same curve with its domain mapped affinely onto [0, 1] (the ends exactly)."""
    lo, hi = curve.domain
    if (lo, hi) == (0.0, 1.0):
        return curve
    with np.errstate(over="ignore", divide="ignore", invalid="ignore"):
        knots = (curve.knots - lo) / (hi - lo)
    if not np.all(np.isfinite(knots)):
        raise InputError(
            f"the knot vector's domain [{lo:.6g}, {hi:.6g}] is too short for its other knots",
            expected="a domain of normal width (the knots are normalized to [0, 1])",
        )
    p = curve.degree
    knots[p], knots[-p - 1] = 0.0, 1.0  # (x - lo) / (hi - lo) is exact there; said once more
    return NurbsCurve(
        degree=p, knots=knots, control_points=curve.control_points, weights=curve.weights
    )
