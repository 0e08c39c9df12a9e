"""The issue's cases by name (issue 15, 'Why'), and each defect the corpus found.

Each is (name, how it is made from the seeds, the exit code, a piece of its one
``error:`` line). A builder takes the seeds (:func:`fuzz.corpus.base_files`)
and returns a :class:`fuzz.corpus.Case`.
"""

from __future__ import annotations

import yaml

from fuzz.corpus import LIMIT, ROOT, Case

ROBOT = ROOT / "configs/robots/ffsr4.yaml"


def _curve(seeds, change, name="curve.yaml", key="curve:demo.yaml") -> Case:
    doc = yaml.safe_load(seeds[key].read_text())
    change(doc)
    argv = ["interpolate", f"{{tmp}}/in/{name}", *LIMIT, "-o", "{tmp}/sp.csv"]
    return Case(name, argv, {name: yaml.safe_dump(doc).encode()})


def _set(path: list, value):
    def change(doc):
        target = doc
        for key in path[:-1]:
            target = target[key]
        target[path[-1]] = value

    return change


def _text(name: str, argv: list, data: str | bytes) -> Case:
    return Case(name, argv, {name: data.encode() if isinstance(data, str) else data})


def _fit(name, data, *extra):
    return _text(name, ["fit", f"{{tmp}}/in/{name}", *extra, "-o", "{tmp}/out.yaml"], data)


def _robot(text_of):
    text = text_of(ROBOT.read_text())
    return _text("robot.yaml", ["robot", "show", "{tmp}/in/robot.yaml"], text)


def _job(seeds, text):
    return _text("job.yaml", ["run", "{tmp}/in/job.yaml", "-o", "{tmp}/out", "--no-plots"], text)


def _setpoints(seeds, column: str, value: str):
    lines = seeds["sp:plain.csv"].read_text().splitlines()
    head = next(i for i, line in enumerate(lines) if line.startswith("t,"))
    cells = lines[head + 3].split(",")
    cells[lines[head].split(",").index(column)] = value
    lines[head + 3] = ",".join(cells)
    argv = ["plot", "{tmp}/in/sp.csv", "-o", "{tmp}/plots", "--dpi", "50"]
    return _text("sp.csv", argv, "\n".join(lines) + "\n")


def _option(seeds, *option):
    argv = ["interpolate", seeds["curve:small.yaml"], *option, *LIMIT, "-o", "{tmp}/sp.csv"]
    return Case("option", argv)


ONE_JOINT = """format: nurbs-robot/1
name: one
convention: standard
joints:
  - {type: revolute, a: 0, alpha: 0, d: 0, limits: [-170deg, 170deg], vmax: 90deg/s, amax: 720deg/s^2}
tool: {xyz: [0, 0, 0.1], rpy: [0, 0, 0]}
home: [0]
"""
ALTERNATING = [1e-8 if i % 2 else 1e8 for i in range(13)]

NAMED = [
    (
        "csv_cell_over_131072",
        lambda s: _fit("w.csv", "x,y,z\n0,0,0\n1," + "2" * 140_000 + ",3\n"),
        2,
        "w.csv:3: a row of 140004 characters",
    ),
    (
        "json_int_over_4300_digits",
        lambda s: _text(
            "c.json",
            ["interpolate", "{tmp}/in/c.json", "-o", "{tmp}/sp.csv"],
            s["curve:small.json"].read_text().replace("0.4", "9" * 5000, 1),
        ),
        2,
        "malformed JSON: Exceeds the limit (4300 digits)",
    ),
    (
        "summary_int_over_4300_digits",
        lambda s: _text(
            "s.json",
            [
                "interpolate",
                s["curve:small.yaml"],
                "--robot",
                ROBOT,
                "--start-from",
                "{tmp}/in/s.json",
                "-o",
                "{tmp}/sp.csv",
            ],
            '{"end_q": [' + "9" * 5000 + "]}",
        ),
        2,
        "not JSON (Exceeds the limit (4300 digits)",
    ),
    (
        "yaml_int_10e400_in_control_points",
        lambda s: _text(
            "c.yaml",
            ["interpolate", "{tmp}/in/c.yaml", "-o", "{tmp}/sp.csv"],
            s["curve:demo.yaml"].read_text().replace("- [0.742,", "- [1" + "0" * 400 + ",", 1),
        ),
        2,
        "(401 digits) is beyond the float range",
    ),
    (
        "control_points_1e300",
        lambda s: _curve(s, _set(["control_points", 3], [1e300, 0, 0])),
        2,
        "control_points[3] = [1e+300, 0, 0] m is too far out",
    ),
    (
        "weights_alternating_1e-8_1e8",
        lambda s: _curve(s, _set(["weights"], ALTERNATING)),
        2,
        "weights from 1e-08 to 1e+08 span a ratio of 1e+16",
    ),
    (
        "one_weight_1e12",
        lambda s: _curve(s, _set(["weights", 5], 1e12)),
        2,
        "span a ratio of 1e+12 (expected a largest / smallest weight of at most 10000)",
    ),
    (
        "zero_length_curve",
        lambda s: _curve(s, _set(["control_points"], [[0.1, 0.2, 0.3]] * 13)),
        2,
        "the curve has no length",
    ),
    (
        "job_with_empty_waypoints",
        lambda s: _job(s, f"format: nurbs-job/1\nwaypoints:\nrobot: {ROBOT}\n"),
        2,
        "job.yaml:2: key 'waypoints' is empty",
    ),
    (
        "robot_limits_1e308",
        lambda s: _robot(
            lambda t: t.replace("limits: [-170deg, 170deg]", "limits: [-1e308, 1e308]")
        ),
        2,
        "joint 1: field 'limits' lower is -1e+308 rad",
    ),
    (
        "tool_offset_1e308",
        lambda s: _robot(lambda t: t.replace("tool: {xyz: [0, 0, 0]", "tool: {xyz: [1e308, 0, 0]")),
        2,
        "tool xyz[0] is 1e+308 m",
    ),
    ("plot_setpoint_x_1e300", lambda s: _setpoints(s, "x", "1e300"), 2, "sp.csv:"),
    ("tol_1e-300", lambda s: _option(s, "--tol", "1e-300"), 2, "--tol '1e-300' is below 1e-12 m"),
    (
        "jmax_1e-300",
        lambda s: _option(s, "--amax", "5", "--jmax", "1e-300"),
        2,
        "--jmax '1e-300' is below",
    ),
    ("period_1e-300", lambda s: _option(s, "--period", "1e-300"), 2, "--period '1e-300' is below"),
    (
        "one_joint_arm_tool_on_its_axis",
        lambda s: _text(
            "one.yaml",
            [
                "interpolate",
                s["curve:small.yaml"],
                "--robot",
                "{tmp}/in/one.yaml",
                "-o",
                "{tmp}/sp.csv",
            ],
            ONE_JOINT,
        ),
        1,
        "is singular (shoulder singularity",
    ),
    # found by the corpus
    (
        "quantity_of_200000_spaces",
        lambda s: _robot(
            lambda t: t.replace("amax: 720deg/s^2}", "amax: '720deg/s^2" + " " * 200_000 + "'}", 1)
        ),
        2,
        "field 'amax' is a text of 200010 characters",
    ),
    (
        "points_key_given_twice",
        lambda s: _fit(
            "w.yaml",
            "units: mm\npoints:\n  - [0, 0, 0]\n  - [100, 0, 0]\npoints:\n  - [0, 0, 0]\n  - [100, 10, 0]\n  - [200, 0, 0]\n",
        ),
        0,
        "",
    ),
    (
        "format_is_a_list",
        lambda s: _fit("w.yaml", "format: [1, 2]\npoints: [[0, 0, 0], [1, 0, 0]]\n"),
        2,
        "format [1, 2] (expected nurbs-waypoints/1",
    ),
    (
        "knot_span_of_5e-324",
        lambda s: _curve(s, _set(["knots", 4], 5e-324)),
        2,
        "knots[4] - knots[3] = 4.94066e-324 is round-off",
    ),
    (
        "waypoint_at_1e16_m",
        lambda s: _fit(
            "w.csv", "x,y,z\n12345678901234567890,0,0\n0.1,0,0\n0.2,0.1,0\n", "--units", "mm"
        ),
        2,
        "w.csv:2: waypoint #1 is 1.23457e+16 m out",
    ),
    (
        "job_name_with_a_newline",
        lambda s: _job(s, f"waypoints: {s['wp:small.csv']}\nname: |\n  text\n"),
        2,
        "key 'name' is 'text\\n'",
    ),
    (
        "unknown_key_of_1000_characters",
        lambda s: _fit("w.yaml", "points: [[0, 0, 0], [1, 0, 0]]\n" + "k" * 1000 + ": 1\n"),
        0,
        "",
    ),
    (
        "setpoint_metadata_int_of_5000_digits",
        lambda s: _text(
            "sp.csv",
            ["plot", "{tmp}/in/sp.csv", "-o", "{tmp}/plots", "--dpi", "50"],
            "# period: " + "9" * 5000 + "\n" + s["sp:plain.csv"].read_text(),
        ),
        0,
        "",
    ),
]
