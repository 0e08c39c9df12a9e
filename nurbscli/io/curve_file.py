"""Curve files: ``format: nurbs-curve/1``, YAML by default, JSON for ``.json``."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from nurbscli.curve.fitting import Fit
from nurbscli.curve.nurbs import NurbsCurve
from nurbscli.errors import InputError, key_label
from nurbscli.io.atomic import read_text, write_text
from nurbscli.io.yamlsafe import check_keys, load_yaml, require_kind, safe_dump
from nurbscli.modes import EndCondition, Parametrization
from nurbscli.units import parse_unit

CURVE_FORMAT = "nurbs-curve/1"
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
    c = fit.curve
    return {
        "format": CURVE_FORMAT,
        "units": "m",
        "degree": c.degree,
        "knots": c.knots.tolist(),
        "control_points": c.control_points.tolist(),
        "weights": c.weights.tolist(),
        "waypoints": fit.waypoints.tolist(),
        "waypoint_params": fit.params.tolist(),
        "parametrization": Parametrization.parse(fit.parametrization, "parametrization").value,
        "end": EndCondition.parse(fit.end, "end").value,
        **({"name": fit.name} if fit.name else {}),
    }


def dump_curve(fit: Fit, as_json: bool = False) -> str:
    doc = curve_document(fit)
    if as_json:
        return json.dumps(doc, indent=1) + "\n"
    return safe_dump(doc)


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
    else:
        doc = load_yaml(text, name)
    return curve_from_document(doc, name)


def curve_from_document(doc, name: str) -> Fit:
    doc = require_kind(doc, "curve", name, "a mapping with degree, knots, control_points")
    check_keys(doc, _KEYS, name)
    fmt = doc.get("format", CURVE_FORMAT)
    if fmt != CURVE_FORMAT:
        raise InputError(f"format {fmt!r}", expected=CURVE_FORMAT, file=name)
    for key in ("degree", "knots", "control_points"):
        if key not in doc:
            raise InputError(
                f"missing key {key!r}", expected="degree, knots and control_points", file=name
            )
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
    try:
        parametrization = Parametrization.parse(
            doc.get("parametrization", "chord"), "parametrization"
        )
        end = EndCondition.parse(doc.get("end", "natural"), "end")
    except InputError as exc:
        raise exc.labelled(key_label, file=name) from None
    label = doc.get("name")
    return Fit(
        curve=curve,
        waypoints=waypoints,
        params=params,
        parametrization=parametrization,
        end=end,
        name=label if isinstance(label, str) and label else None,
    )
