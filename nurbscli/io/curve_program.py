"""The keys format ``nurbs-curve/2`` adds (spec section 2): stops, feeds, the fit block,
where the waypoints came from; written from a :class:`~nurbscli.curve.Fit`, and
read back strictly (every key known, every value checked: they change the motion).
"""

from __future__ import annotations

import math

import numpy as np

from nurbscli.curve.fit_records import Blends, FitReport, FitStops, Merged
from nurbscli.curve.fitting import Fit, SegmentFeed, Stop
from nurbscli.errors import InputError
from nurbscli.modes import Orientation

PROGRAM_KEYS = ("stops", "feeds", "fit", "source", "waypoint_lines")
FIT_KEYS = (
    "polyline_deviation",
    "waypoint_deviation",
    "n_control_points",
    "merged",
    "stops",
    "blends",
)
RECORD_KEYS = {
    "merged": ("waypoint", "into", "distance"),
    "stops": ("waypoint", "u", "dwell", "reason"),
    "blends": ("waypoint", "u", "requested", "used", "turn", "u_start", "u_end", "zone"),
}
ORIENTATION_KEYS = ("orientation", "orientations", "departures")
"""The orientation's keys (formats-2 section 2); ``departures`` (one per
waypoint, as ``orientations``) only where merged waypoints reorient at a stop."""
NOT_YET = ORIENTATION_KEYS  # the curve file's reader accepts them among the program keys
QUAT_TOL = 1e-6  # a stored quaternion is unit to this (17 digits are written)


def needs_program_format(fit: Fit) -> bool:
    """Format 2 is written only for a program with stops (interior, or ends that
    dwell), feeds, blends, or fitted with a tolerance."""
    report = fit.report
    extra = report is not None and (len(report.blends) > 0 or report.approximating)
    oriented = fit.orientation is not Orientation.FREE
    return bool(fit.stops or fit.feeds or extra or oriented)


def program_keys(fit: Fit) -> dict:
    """The format-2 keys of a fit, as plain Python (the ends are always stops)."""
    lo, hi = fit.curve.domain
    ends = {s.u: s.dwell for s in fit.stops if s.u in (lo, hi)}
    stops = [{"u": lo, "dwell": ends.get(lo, 0.0)}]
    stops += [{"u": s.u, "dwell": s.dwell} for s in fit.stops if lo < s.u < hi]
    stops.append({"u": hi, "dwell": ends.get(hi, 0.0)})
    report = fit.report or FitReport(
        polyline_deviation=0.0, waypoint_deviation=0.0, n_control_points=len(fit.curve.weights)
    )
    block = {
        "polyline_deviation": report.polyline_deviation,
        "waypoint_deviation": report.waypoint_deviation,
        "n_control_points": report.n_control_points,
        "merged": [
            {"waypoint": r.waypoint, "into": r.into, "distance": r.distance} for r in report.merged
        ],
        "stops": [_record(r, RECORD_KEYS["stops"]) for r in report.stops],
        "blends": [_record(r, RECORD_KEYS["blends"]) for r in report.blends],
    }
    keys = {
        "stops": stops,
        "feeds": [{"u0": f.u0, "u1": f.u1, "vmax": f.vmax} for f in fit.feeds],
        "fit": block,
    }
    if fit.orientation is not Orientation.FREE:
        keys["orientation"] = str(fit.orientation)
        if fit.orientations is not None:
            keys["orientations"] = np.asarray(fit.orientations, dtype=float)
            dep = fit.departures
            if dep is not None and not np.array_equal(dep, fit.orientations):
                keys["departures"] = np.asarray(dep, dtype=float)
    if fit.source is not None:
        keys["source"] = fit.source
    if fit.waypoint_lines:
        keys["waypoint_lines"] = np.array([0 if v is None else v for v in fit.waypoint_lines])
    return keys


def _record(record, keys) -> dict:
    return {k: getattr(record, k) for k in keys}


def _fail(what: str, name: str, expected: str) -> InputError:
    return InputError(what, expected=expected, file=name)


def _mapping(value, keys, what: str, name: str) -> dict:
    """A mapping with exactly ``keys``."""
    if not isinstance(value, dict) or set(value) != set(keys):
        raise _fail(f"{what} is {value!r}", name, "a mapping with keys " + ", ".join(keys))
    return value


def _number(value, what: str, name: str, low: float = -math.inf, strict: bool = False) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise _fail(f"{what} is {value!r}", name, "a finite number")
    if value < low or (strict and value == low):
        raise _fail(f"{what} is {value!r}", name, f"a number {'>' if strict else '>='} {low:g}")
    return float(value)


def _list(doc: dict, key: str, name: str) -> list:
    if key not in doc:
        raise _fail(f"format nurbs-curve/2 without key {key!r}", name, ", ".join(PROGRAM_KEYS[:3]))
    if not isinstance(doc[key], list):
        raise _fail(f"{key} is {doc[key]!r}", name, "a list")
    return doc[key]


def read_program_keys(doc: dict, curve, name: str, n_waypoints: int, to_unit) -> dict:
    """Fit fields (stops, feeds, report, source, waypoint_lines, waypoint_numbers)
    from a format-2 document, checked against ``curve`` (the file's knots);
    every parameter mapped by ``to_unit`` (the knots' normalization to [0, 1])."""
    orientation = _orientation_keys(doc, name, n_waypoints)
    lo, hi = curve.domain
    stops = [_stop(s, k, curve, name) for k, s in enumerate(_list(doc, "stops", name))]
    if len(stops) < 2 or stops[0].u != lo or stops[-1].u != hi:
        raise _fail("stops do not start and end at the curve's ends", name, "the ends as stops")
    if any(b.u <= a.u for a, b in zip(stops, stops[1:], strict=False)):
        raise _fail("stops are not in increasing u", name, "stops in increasing u")
    feeds = [_feed(f, k, lo, hi, name) for k, f in enumerate(_list(doc, "feeds", name))]
    if "fit" not in doc:
        raise _fail("format nurbs-curve/2 without key 'fit'", name, "the fit block")
    report = _report(doc["fit"], name, not (stops[1:-1] or feeds), to_unit)
    source = doc.get("source")
    if source is not None and not isinstance(source, str):
        raise _fail(f"source is {source!r}", name, "a file name")
    lines = doc.get("waypoint_lines", [])
    if not isinstance(lines, list) or (lines and len(lines) != n_waypoints):
        raise _fail("waypoint_lines is not one line per waypoint", name, "a list of line numbers")
    numbers = _numbers(report, n_waypoints)
    params = to_unit(np.asarray(doc.get("waypoint_params") or [], dtype=float))
    at = _waypoint_at(report, params, numbers)
    kept = []
    for s in stops:
        if lo < s.u < hi or s.dwell > 0:
            u = float(to_unit(s.u))
            kept.append(Stop(u=u, dwell=s.dwell, waypoint=at.get(u)))
    feeds = [
        SegmentFeed(
            u0=float(to_unit(f.u0)),
            u1=float(to_unit(f.u1)),
            vmax=f.vmax,
            waypoint=at.get(float(to_unit(f.u1))),
        )
        for f in feeds
    ]
    return {
        "stops": tuple(kept),
        "feeds": tuple(feeds),
        "report": report,
        "source": source,
        "waypoint_lines": tuple(int(_number(v, "waypoint_lines", name, 0)) or None for v in lines),
        "waypoint_numbers": numbers,
        **orientation,
    }


def _quaternions(value, key: str, name: str, n: int) -> np.ndarray:
    """(n, 4) unit quaternions [w, x, y, z] from a list of lists, checked."""
    try:
        q = np.array(value, dtype=float)
    except (TypeError, ValueError):
        q = np.zeros((0,))
    if q.shape != (n, 4) or not np.isfinite(q).all():
        raise _fail(f"{key} is not {n} quaternions", name, "one [w, x, y, z] per waypoint")
    norm = np.linalg.norm(q, axis=1)
    bad = np.flatnonzero(np.abs(norm - 1.0) > QUAT_TOL)
    if bad.size:
        raise _fail(
            f"{key}[{bad[0]}] has norm {norm[bad[0]]:.9g}", name, "unit quaternions [w, x, y, z]"
        )
    return q / norm[:, None]


def _orientation_keys(doc: dict, name: str, n: int) -> dict:
    """The Fit's orientation fields from a format-2 document (free when absent)."""
    if "orientation" not in doc:
        if "orientations" in doc or "departures" in doc:
            raise _fail("orientations without key 'orientation'", name, "orientation: MODE")
        return {}
    try:
        mode = Orientation.parse(doc["orientation"], "orientation")
    except InputError as exc:
        raise _fail(f"orientation is {doc['orientation']!r}", name, exc.expected) from None
    out: dict = {"orientation": mode}
    if "orientations" in doc:
        out["orientations"] = _quaternions(doc["orientations"], "orientations", name, n)
        out["departures"] = out["orientations"]
        if "departures" in doc:
            out["departures"] = _quaternions(doc["departures"], "departures", name, n)
    elif mode is Orientation.TAUGHT:
        raise _fail("orientation taught without key 'orientations'", name, "orientations: [...]")
    return out


def _stop(value, k: int, curve, name: str) -> Stop:
    s = _mapping(value, ("u", "dwell"), f"stops[{k}]", name)
    u = _number(s["u"], f"stops[{k}].u", name)
    dwell = _number(s["dwell"], f"stops[{k}].dwell", name, 0.0)
    lo, hi = curve.domain
    at_knot = np.count_nonzero(curve.knots == u) >= curve.degree
    if not (u in (lo, hi) or (lo < u < hi and at_knot)):
        raise _fail(
            f"stops[{k}].u = {u!r} is not a knot of multiplicity {curve.degree}",
            name,
            "a stop at a C0 joint of the curve",
        )
    return Stop(u=u, dwell=dwell)


def _feed(value, k: int, lo: float, hi: float, name: str) -> SegmentFeed:
    f = _mapping(value, ("u0", "u1", "vmax"), f"feeds[{k}]", name)
    u0, u1 = _number(f["u0"], f"feeds[{k}].u0", name), _number(f["u1"], f"feeds[{k}].u1", name)
    if not lo <= u0 < u1 <= hi:
        raise _fail(f"feeds[{k}] spans [{u0!r}, {u1!r}]", name, "u0 < u1 inside the curve's domain")
    return SegmentFeed(u0=u0, u1=u1, vmax=_number(f["vmax"], f"feeds[{k}].vmax", name, 0.0, True))


def _records(block: dict, key: str, name: str) -> dict[str, list]:
    """One list of the fit block as columns, every field checked."""
    fields = RECORD_KEYS[key]
    items = block[key]
    if not isinstance(items, list):
        raise _fail(f"fit.{key} is {items!r}", name, "a list")
    rows = [_mapping(r, fields, f"fit.{key}[{k}]", name) for k, r in enumerate(items)]
    columns = {f: [r[f] for r in rows] for f in fields}
    for f, values in columns.items():
        for k, v in enumerate(values):
            what = f"fit.{key}[{k}].{f}"
            if f == "reason":
                if not isinstance(v, str):
                    raise _fail(f"{what} is {v!r}", name, "a word such as reversal")
            elif f in ("waypoint", "into"):
                if isinstance(v, bool) or not isinstance(v, int) or v < 1:
                    raise _fail(f"{what} is {v!r}", name, "a waypoint number >= 1")
            else:
                _number(v, what, name)
    return columns


def _report(value, name: str, approximating: bool, to_unit) -> FitReport:
    block = _mapping(value, FIT_KEYS, "fit", name)
    merged, stops, blends = (_records(block, k, name) for k in ("merged", "stops", "blends"))
    n = block["n_control_points"]
    if isinstance(n, bool) or not isinstance(n, int) or n < 2:
        raise _fail(f"fit.n_control_points is {n!r}", name, "an integer >= 2")
    stops["u"] = to_unit(np.array(stops["u"], dtype=float))
    for f in ("u", "u_start", "u_end"):
        blends[f] = to_unit(np.array(blends[f], dtype=float))
    return FitReport(
        polyline_deviation=_number(
            block["polyline_deviation"], "fit.polyline_deviation", name, 0.0
        ),
        waypoint_deviation=_number(
            block["waypoint_deviation"], "fit.waypoint_deviation", name, 0.0
        ),
        n_control_points=n,
        merged=tuple(
            Merged(waypoint=w, into=i, distance=float(d))
            for w, i, d in zip(merged["waypoint"], merged["into"], merged["distance"], strict=True)
        ),
        stops=FitStops(**stops),
        blends=Blends(**blends),
        approximating=approximating,
    )


def _waypoint_at(report: FitReport, params: np.ndarray, numbers) -> dict[float, int]:
    """The taught waypoint at each parameter of a waypoint (its number), and the fit
    block's stops' waypoints: the file's stops and feeds name their waypoint again."""
    numbers = numbers or range(1, len(params) + 1)
    at = {float(u): int(n) for u, n in zip(params.tolist(), numbers, strict=False)}
    at.update(zip(report.stops.u.tolist(), report.stops.waypoint.astype(int).tolist(), strict=True))
    return at


def _numbers(report: FitReport, n_waypoints: int) -> tuple[int, ...]:
    """The kept waypoints' taught numbers: 1..m without the merged ones."""
    if not report.merged:
        return ()
    gone = {r.waypoint for r in report.merged}
    numbers = [k for k in range(1, n_waypoints + len(gone) + 1) if k not in gone]
    return tuple(numbers) if len(numbers) == n_waypoints else ()
