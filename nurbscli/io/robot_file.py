"""Robot files: ``format: nurbs-robot/1`` YAML with a D-H table.

```yaml
format: nurbs-robot/1
name: ur5
convention: standard            # standard | modified
joints:                         # base to tip
  - {type: revolute, a: 0, alpha: 90deg, d: 89.159mm, offset: 0,
     limits: [-360deg, 360deg], vmax: 180deg/s, amax: 400deg/s^2, jmax: 4000deg/s^3,
     name: shoulder_pan_joint}
  - {type: prismatic, a: 0, alpha: 0, theta: 0, limits: [0, 0.3], vmax: 0.5, amax: 2}
base: {xyz: [0, 0, 0], rpy: [0, 0, 0]}      # optional
tool: {xyz: [0, 0, 0.1], rpy: [0, 0, 0]}    # optional: the tool point
home: [0, -90deg, ...]                      # one value per joint
task: [x, y, z, roll, pitch, yaw]           # optional, see Robot.task
```

Every value goes through :func:`nurbscli.units.parse_quantity` (a bare
number is SI). Unknown keys are warned about and ignored; everything else
that is wrong is an :class:`InputError` naming the file, the joint (1-based)
and the field.
"""

from __future__ import annotations

from pathlib import Path

from nurbscli.errors import InputError
from nurbscli.io.atomic import read_text
from nurbscli.io.yamlsafe import check_keys, load_yaml
from nurbscli.robot.model import (
    CONVENTIONS,
    JOINT_TYPES,
    TASK_ROWS,
    TASKS,
    Joint,
    Robot,
    transform_from_xyz_rpy,
)
from nurbscli.units import parse_quantity

FORMAT = "nurbs-robot/1"
_TOP_KEYS = {"format", "name", "convention", "joints", "base", "tool", "home", "task"}
_COMMON_JOINT_KEYS = {"type", "a", "alpha", "offset", "limits", "vmax", "amax", "jmax", "name"}
_FRAME_KEYS = {"xyz", "rpy"}


def _warn_unknown(doc: dict, known: set[str], name: str, where: str) -> None:
    check_keys(doc, known, f"{name}: {where}".rstrip(": "), "key")


# The largest length in a robot file [m] (links, offsets, the tool and the base,
# a prismatic stroke) and the widest joint range [rad] (about 160 turns): past
# these no arm exists, and the kinematics' products overflow (a tool 1e308 m out
# gave 'reach: ~inf mm').
MAX_LENGTH = 1e3
MAX_ANGLE = 1e3


def _bounded(value: float, kind: str, what: str, name: str) -> float:
    """``value`` [SI] when within the robot file's range of its kind, else an InputError."""
    top = MAX_LENGTH if kind == "length" else MAX_ANGLE
    if abs(value) > top:
        unit = "m" if kind == "length" else "rad"
        raise InputError(
            f"{what} is {value:g} {unit}",
            expected=f"at most {top:g} {unit} in size"
            + (" (1 km: no arm is larger)" if kind == "length" else " (about 160 turns)"),
            file=name,
        )
    return value


def _vector3(value, kind: str, name: str, what: str) -> list[float]:
    if not isinstance(value, list) or len(value) != 3:
        raise InputError(
            f"{what} = {value!r} is not a list of 3 values",
            expected=f"[x, y, z] ({kind})",
            file=name,
        )
    return [
        _bounded(parse_quantity(v, kind, what=f"{what}[{i}]"), kind, f"{what}[{i}]", name)
        for i, v in enumerate(value)
    ]


def _frame(doc, name: str, what: str):
    if doc is None:
        return transform_from_xyz_rpy([0.0, 0.0, 0.0], [0.0, 0.0, 0.0])
    if not isinstance(doc, dict):
        raise InputError(
            f"{what} is a {type(doc).__name__}",
            expected="a mapping {xyz: [..], rpy: [..]}",
            file=name,
        )
    _warn_unknown(doc, _FRAME_KEYS, name, f"{what}: ")
    xyz = _vector3(doc.get("xyz", [0, 0, 0]), "length", name, f"{what} xyz")
    rpy = _vector3(doc.get("rpy", [0, 0, 0]), "angle", name, f"{what} rpy")
    return transform_from_xyz_rpy(xyz, rpy)


def _joint(doc, i: int, name: str) -> Joint:
    """One entry of 'joints' (1-based ``i``), in named steps."""
    where = f"joint {i}"
    jtype = _joint_type(doc, where, name)
    revolute = jtype == "revolute"
    values = _table_values(doc, where, jtype, name)
    var_kind = "angle" if revolute else "length"
    limits = _joint_limits(doc["limits"], where, var_kind, name)
    rates = _rate_limits(doc, where, revolute)
    jname = _joint_name(doc.get("name"), where, name)
    return Joint(type=jtype, limits=limits, name=jname, **rates, **values)


def _joint_type(doc, where: str, name: str) -> str:
    """The joint's 'type' (the entry must be a mapping that gives one)."""
    if not isinstance(doc, dict):
        raise InputError(
            f"{where} is a {type(doc).__name__}",
            expected="a mapping {type: .., a: .., ...}",
            file=name,
        )
    if "type" not in doc:
        raise InputError(
            f"{where}: missing field 'type'", expected="type: revolute or prismatic", file=name
        )
    jtype = doc["type"]
    if jtype not in JOINT_TYPES:
        raise InputError(
            f"{where}: field 'type' = {jtype!r} is unknown",
            expected="revolute or prismatic",
            file=name,
        )
    return jtype


def _table_values(doc: dict, where: str, jtype: str, name: str) -> dict:
    """The D-H row: a, alpha, the fixed entry (d or theta) and the offset, in SI."""
    revolute = jtype == "revolute"
    fixed, variable = ("d", "theta") if revolute else ("theta", "d")
    if variable in doc:
        raise InputError(
            f"{where} ({jtype}): field {variable!r} is the joint variable, not a table entry",
            expected=f"{fixed!r} for a {jtype} joint; a constant shift of the variable goes in 'offset'",
            file=name,
        )
    _warn_unknown(doc, _COMMON_JOINT_KEYS | {fixed}, name, f"{where}: ")
    for key in ("a", "alpha", fixed, "limits"):
        if key not in doc:
            raise InputError(
                f"{where} ({jtype}): missing field {key!r}",
                expected=f"a value for {key!r}",
                file=name,
            )
    var_kind = "angle" if revolute else "length"
    kinds = {"a": "length", "alpha": "angle", fixed: "length" if fixed == "d" else "angle"}
    kinds["offset"] = var_kind
    values = {}
    for key, kind in kinds.items():
        what = f"{where}: field {key!r}"
        value = parse_quantity(doc.get(key, 0), kind, what=what)
        values[key] = _bounded(value, kind, what, name)
    return values


def _joint_limits(limits, where: str, var_kind: str, name: str) -> tuple[float, float]:
    """The 'limits' pair [lo, hi], lo < hi, in SI."""
    if not isinstance(limits, list) or len(limits) != 2:
        raise InputError(
            f"{where}: field 'limits' = {limits!r} is not a pair",
            expected=f"[lo, hi] ({var_kind}s)",
            file=name,
        )
    lo, hi = (
        _bounded(
            parse_quantity(v, var_kind, what=f"{where}: field 'limits' {end}"),
            var_kind,
            f"{where}: field 'limits' {end}",
            name,
        )
        for v, end in zip(limits, ("lower", "upper"), strict=True)
    )
    if not lo < hi:
        raise InputError(
            f"{where}: field 'limits' [{limits[0]}, {limits[1]}] is reversed or empty",
            expected="[lo, hi] with lo < hi",
            file=name,
        )
    return lo, hi


# The kinds of a joint's rate limits, revolute and prismatic.
_RATE_KINDS = {
    "vmax": ("angular_speed", "speed"),
    "amax": ("angular_accel", "accel"),
    "jmax": ("angular_jerk", "jerk"),
}


def _rate_limits(doc: dict, where: str, revolute: bool) -> dict:
    """vmax, amax and jmax in SI (None where absent or null)."""
    out = {}
    for key, kinds in _RATE_KINDS.items():
        value = doc.get(key)
        out[key] = (
            None
            if value is None
            else parse_quantity(
                value, kinds[0 if revolute else 1], what=f"{where}: field {key!r}", positive=True
            )
        )
    return out


def _joint_name(jname, where: str, name: str) -> str | None:
    """The joint's 'name', stripped (None: absent)."""
    if jname is not None and not (isinstance(jname, str) and jname.strip()):
        raise InputError(
            f"{where}: field 'name' = {jname!r} is not a non-empty string",
            expected="a joint name",
            file=name,
        )
    return None if jname is None else jname.strip()


def parse_robot(doc, name: str, default_name: str = "robot") -> Robot:
    """Build a :class:`~nurbscli.robot.model.Robot` from a parsed document.

    Parameters
    ----------
    doc : the YAML document (a mapping)
    name : the source's display name, for messages
    default_name : the robot's name when the document has none
    """
    _check_document(doc, name)
    robot_name = _robot_name(doc.get("name", default_name), name)
    convention = _convention(doc, name)
    joints = _joints(doc.get("joints"), name)
    try:
        base = _frame(doc.get("base"), name, "base")
        tool = _frame(doc.get("tool"), name, "tool")
    except InputError as exc:
        raise exc.located(file=name) from None
    home = _home(doc, joints, name)
    task = _task(doc.get("task"), len(joints), name)
    try:
        return Robot(
            name=robot_name,
            convention=convention,
            joints=tuple(joints),
            base=base,
            tool=tool,
            home=home,
            task=task,
        )
    except InputError as exc:
        raise exc.located(file=name) from None


def _check_document(doc, name: str) -> None:
    """A mapping of this format (unknown keys warned about)."""
    if not isinstance(doc, dict):
        raise InputError(
            f"the document is a {type(doc).__name__}, not a mapping",
            expected=f"a {FORMAT} mapping",
            file=name,
        )
    _warn_unknown(doc, _TOP_KEYS, name, "")
    fmt = doc.get("format", FORMAT)
    if fmt != FORMAT:
        raise InputError(f"format {fmt!r} is not supported", expected=FORMAT, file=name)


def _robot_name(robot_name, name: str) -> str:
    if not isinstance(robot_name, str) or not robot_name.strip():
        raise InputError(
            f"field 'name' = {robot_name!r} is not a non-empty string",
            expected="a robot name",
            file=name,
        )
    return robot_name.strip()


def _convention(doc: dict, name: str) -> str:
    if "convention" not in doc:
        raise InputError("missing field 'convention'", expected="standard or modified", file=name)
    convention = doc["convention"]
    if convention not in CONVENTIONS:
        raise InputError(
            f"field 'convention' = {convention!r} is unknown",
            expected="standard or modified",
            file=name,
        )
    return convention


def _joints(joints_doc, name: str) -> list[Joint]:
    """The 'joints' list, base to tip, with distinct names."""
    if joints_doc is None or (isinstance(joints_doc, list) and not joints_doc):
        raise InputError("no joints", expected="a non-empty list 'joints', base to tip", file=name)
    if not isinstance(joints_doc, list):
        raise InputError(
            f"field 'joints' is a {type(joints_doc).__name__}",
            expected="a list of joints",
            file=name,
        )
    joints = []
    for i, jd in enumerate(joints_doc, 1):
        try:
            joints.append(_joint(jd, i, name))
        except InputError as exc:
            raise exc.located(file=name) from None
    names = [j.name for j in joints if j.name is not None]
    if len(set(names)) != len(names):
        dup = next(x for x in names if names.count(x) > 1)
        raise InputError(
            f"joint name {dup!r} is given twice", expected="distinct joint names", file=name
        )
    return joints


def _home(doc: dict, joints: list[Joint], name: str) -> list[float]:
    """'home': one value per joint, strictly inside its limits, in SI."""
    if "home" not in doc:
        raise InputError(
            "missing field 'home'", expected=f"a list of {len(joints)} joint values", file=name
        )
    home_doc = doc["home"]
    if not isinstance(home_doc, list) or len(home_doc) != len(joints):
        got = len(home_doc) if isinstance(home_doc, list) else type(home_doc).__name__
        raise InputError(
            f"field 'home' has {got} values for {len(joints)} joints",
            expected=f"{len(joints)} values, one per joint",
            file=name,
        )
    home = []
    for i, (hv, jt) in enumerate(zip(home_doc, joints, strict=True), 1):
        kind = "angle" if jt.revolute else "length"
        try:
            v = parse_quantity(hv, kind, what=f"joint {i}: field 'home'")
        except InputError as exc:
            raise exc.located(file=name) from None
        lo, hi = jt.limits
        if not lo < v < hi:
            raise InputError(
                f"joint {i}: field 'home' = {hv!r} is outside the limits [{lo:.6g}, {hi:.6g}] "
                f"{'rad' if jt.revolute else 'm'}",
                expected="a home strictly inside the joint limits",
                file=name,
            )
        home.append(v)
    return home


def _task(value, n: int, name: str) -> tuple[str, ...] | None:
    """The 'task' key: a list of component names from TASKS (None: absent)."""
    if value is None:
        return None
    forms = ", ".join("[" + ", ".join(t) + "]" for t in TASKS)
    items = value if isinstance(value, list) else None
    if items is None or not all(isinstance(c, str) for c in items) or tuple(items) not in TASKS:
        raise InputError(
            f"field 'task' = {value!r} is unknown", expected=f"one of {forms}", file=name
        )
    rows = TASK_ROWS[tuple(items)]
    if rows > n:
        raise InputError(
            f"field 'task' [{', '.join(items)}] has {rows} constraints for {n} joints",
            expected=f"a task of at most {n} constraints (fewer orientation components)",
            file=name,
        )
    return tuple(items)


def load_robot(path) -> Robot:
    """Read a robot file.

    Parameters
    ----------
    path : str or path-like, a ``nurbs-robot/1`` YAML file

    Returns
    -------
    Robot

    Raises
    ------
    InputError
        Missing file, malformed YAML, a ``!!python`` tag, or any bad field
        (the message names the file, the joint and the field).
    """
    text, name = read_text(path)
    doc = load_yaml(text, name)
    stem = Path(str(path)).stem if str(path) != "-" else "robot"
    return parse_robot(doc, name, default_name=stem or "robot")
