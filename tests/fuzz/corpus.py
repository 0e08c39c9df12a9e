"""The fuzz corpus: a fixed seed, ``N_CASES`` mutations of the shipped inputs over every reader.

:func:`base_files` writes the seeds a case mutates: the shipped waypoint
samples and robots, job configs (their paths made absolute, their schedules
kept small), curve files that ``nurbs fit`` writes (formats 1 and 2, YAML and
JSON), setpoint files (CSV and npz) and a ``summary.json``. :func:`case`
``i`` draws a target (a reader and the command that reaches it) and a
mutation from ``random.Random(f"{SEED}-{i}")``: the corpus is the same on
every machine, and is made at test time (never committed).
"""

from __future__ import annotations

import io
import random
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from fuzz.mutate import NUMBERS, mutate

SEED = 15
N_CASES = 2400
SUBSET_STRIDE = 4  # CI runs every 4th case (600)
ROOT = Path(__file__).resolve().parents[2]
SMALL_CSV = b"x,y,z\n0.40,0,0.30\n0.42,0.02,0.30\n0.44,0,0.31\n0.46,0.03,0.30\n"
PROGRAM_CSV = (
    b"# format: nurbs-waypoints/2\nx,y,z,stop,dwell,feed,blend\n"
    b"400,0,300,,,,\n420,20,300,1,0.2,,\n440,0,310,,,100,\n460,30,300,,,,2\n480,0,300,,,,\n"
)
SMALL_JOB = (
    "format: nurbs-job/1\nname: small\nwaypoints: {small}\nrobot: {robot}\n"
    "period: 4ms\ntol: 5um\nvmax: 300mm/s\namax: 4m/s^2\njmax: 200m/s^3\nmax_setpoints: 2000\n"
)
LIMIT = ["--max-setpoints", "3000"]
OPTION_VALUES = [
    "1e-300",
    "1e300",
    "0",
    "-1",
    "nan",
    "inf",
    "-inf",
    "1e400",
    "9" * 5000,
    "",
    " ",
    "abc",
    "1e-300m",
    "5um",
    "2ms",
    "500mm/s",
    "1e300m/s",
    "5m/s^2",
    "1e-300m/s^3",
    "1,2,3",
    "1,2",
    "nan,nan,nan",
    "1e308,0,0",
    "é",
    "\x00",
    "1" * 200_000,
    "2 ms",
    "0x10",
    "-0",
]
OPTIONS = {
    "interpolate": [
        "--period",
        "--tol",
        "--vmax",
        "--amax",
        "--jmax",
        "--vstep",
        "--max-setpoints",
        "--start-q",
        "--name",
        "--joint-limits",
        "--scheduler",
        "--setpoint-format",
    ],
    "fit": [
        "--units",
        "--blend",
        "--fit-tol",
        "--corner-angle",
        "--start-tangent",
        "--end-tangent",
        "--param",
        "--end",
        "--corners",
        "--angle-units",
    ],
}


@dataclass(frozen=True)
class Case:
    """One CLI run: its input files (name -> bytes, in ``{tmp}/in``) and argv."""

    name: str
    argv: list[str]
    files: dict[str, bytes] = field(default_factory=dict)


def base_files(folder: Path, run) -> dict[str, Path]:
    """Write every seed into ``folder``; ``run(argv)`` runs the CLI. Returns the seeds by name."""
    seeds: dict[str, Path] = {}
    for path in sorted((ROOT / "samples").iterdir()):
        if path.suffix in (".yaml", ".csv") and path.stat().st_size < 4000:
            seeds[f"wp:{path.name}"] = path
    for path in sorted((ROOT / "configs/robots").glob("*.yaml")):
        seeds[f"robot:{path.name}"] = path
    for name, data in {"small.csv": SMALL_CSV, "program.csv": PROGRAM_CSV}.items():
        (folder / name).write_bytes(data)
        seeds[f"wp:{name}"] = folder / name
    robot = ROOT / "configs/robots/ffsr4.yaml"
    fits = {
        "small.yaml": [folder / "small.csv"],
        "small.json": [folder / "small.csv"],
        "program.yaml": [folder / "program.csv", "--units", "mm"],
        "demo.yaml": [ROOT / "samples/ffsr_demo.yaml"],
        "taught.yaml": [ROOT / "samples/taught_program.yaml"],
    }
    for name, args in fits.items():
        _ok(run(["fit", *args, "-o", folder / name]), name)
        seeds[f"curve:{name}"] = folder / name
    small = folder / "small.yaml"
    outputs = {
        "sp.csv": ["--robot", robot, "--period", "8ms", "--summary", folder / "summary.json"],
        "plain.csv": ["--period", "8ms"],
        "sp.npz": ["--robot", robot, "--period", "8ms"],
    }
    for name, args in outputs.items():
        _ok(run(["interpolate", small, *args, "-o", folder / name]), name)
        seeds[f"sp:{name}"] = folder / name
    seeds["summary:summary.json"] = folder / "summary.json"
    jobs = {"small.yaml": SMALL_JOB.format(small=folder / "small.csv", robot=robot)}
    for path in sorted((ROOT / "configs/jobs").glob("*.yaml")):
        jobs[path.name] = _absolute_paths(path)
    for name, text in jobs.items():
        (folder / f"job_{name}").write_text(text)
        seeds[f"job:{name}"] = folder / f"job_{name}"
    return seeds


def _ok(result, name: str) -> None:
    code, _, err = result
    assert code == 0, f"{name}: {err}"


def _absolute_paths(job: Path) -> str:
    """A job file whose waypoints and robot paths no longer depend on where it is."""
    text = job.read_text()
    for key in ("waypoints", "robot"):
        text = re.sub(
            rf"^{key}: (\S+)",
            lambda m, key=key: f"{key}: {(job.parent / m.group(1)).resolve()}",
            text,
            flags=re.M,
        )
    return text


def _argv(kind: str, seed: str, path: str, seeds: dict[str, Path], rng: random.Random) -> list:
    small = seeds["curve:small.yaml"]
    robot = ROOT / "configs/robots/ffsr4.yaml"
    if kind == "wp":
        units = (
            ["--units", "mm"]
            if seed in ("ur5_pick_place.csv", "quarter_arc.csv", "square.csv", "program.csv")
            else []
        )
        return ["fit", path, *units, "-o", "{tmp}/out.yaml"]
    if kind == "curve":
        extra = ["--robot", robot] if seed == "small.yaml" and rng.random() < 0.1 else []
        return ["interpolate", path, *extra, *LIMIT, "-o", "{tmp}/sp.csv"]
    if kind == "robot":
        if rng.random() < 0.75:
            return ["robot", "show", path]
        return [
            "interpolate",
            small,
            "--robot",
            path,
            *LIMIT,
            "--period",
            "8ms",
            "-o",
            "{tmp}/sp.csv",
        ]
    if kind == "job":
        return ["run", path, "-o", "{tmp}/out", "--no-plots", *LIMIT]
    if kind == "sp":
        return ["plot", path, "-o", "{tmp}/plots", "--dpi", "50"]
    if kind == "summary":
        return [
            "interpolate",
            small,
            "--robot",
            robot,
            "--start-from",
            path,
            "--period",
            "8ms",
            *LIMIT,
            "-o",
            "{tmp}/sp.csv",
        ]
    raise AssertionError(kind)


# how often each reader is drawn
KINDS = {"wp": 32, "curve": 28, "robot": 12, "job": 5, "sp": 3, "summary": 5, "option": 15}


def case(i: int, seeds: dict[str, Path]) -> Case:
    """Case ``i`` of the corpus (deterministic in ``SEED`` and ``i``)."""
    rng = random.Random(f"{SEED}-{i}")
    kind = rng.choices(list(KINDS), weights=list(KINDS.values()))[0]
    if kind == "option":
        return _option_case(i, rng, seeds)
    key = rng.choice(sorted(k for k in seeds if k.startswith(kind + ":")))
    seed = key.split(":", 1)[1]
    data = seeds[key].read_bytes()
    if seed.endswith(".npz") and rng.random() < 0.7:
        how, data = "npz", mutate_npz(data, rng)
    else:
        how, data = mutate(data, rng)
    path = f"{{tmp}}/in/{seed}"
    return Case(
        f"{i}-{kind}-{Path(seed).stem}-{how}", _argv(kind, seed, path, seeds, rng), {seed: data}
    )


def _option_case(i: int, rng: random.Random, seeds: dict[str, Path]) -> Case:
    command = rng.choice(sorted(OPTIONS))
    option = rng.choice(OPTIONS[command])
    value = rng.choice(OPTION_VALUES + [n.decode() for n in NUMBERS])
    if command == "fit":
        argv = ["fit", seeds["wp:small.csv"], option, value, "-o", "{tmp}/out.yaml"]
    else:
        robot = ["--robot", ROOT / "configs/robots/ffsr4.yaml"] if option == "--start-q" else []
        limit = [] if option == "--max-setpoints" else LIMIT
        argv = [
            "interpolate",
            seeds["curve:small.yaml"],
            *robot,
            option,
            value,
            *limit,
            "-o",
            "{tmp}/sp.csv",
        ]
    return Case(f"{i}-option-{command}{option}", argv)


def mutate_npz(data: bytes, rng: random.Random) -> bytes:
    """An npz with one array changed: a huge, tiny or non-finite value, a column gone,
    another shape or type, or its metadata garbled."""
    with np.load(io.BytesIO(data), allow_pickle=False) as z:
        arrays = {k: z[k] for k in z.files}
    name = rng.choice(sorted(arrays))
    value = arrays[name]
    how = rng.choice(["value", "drop", "shape", "type", "metadata"])
    if how == "value" and value.dtype.kind == "f" and value.size:
        value = value.copy()
        value.flat[rng.randrange(value.size)] = rng.choice(
            [1e300, -1e300, np.nan, np.inf, 1e-300, 0.0]
        )
        arrays[name] = value
    elif how == "drop":
        del arrays[name]
    elif how == "shape":
        arrays[name] = value.reshape(-1)[: max(0, value.size - rng.choice([1, 2]))].copy()
    elif how == "type":
        arrays[name] = np.array(["text"] * max(1, value.size))
    else:
        arrays["metadata"] = np.array(
            rng.choice(["{", "[]", "null", '{"period": "x"}', "\x00", ""])
        )
    out = io.BytesIO()
    np.savez(out, **arrays)
    return out.getvalue()
