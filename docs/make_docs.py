"""`make docs`: regenerate the README's pictures from the embedded demo, with the tool itself."""

from __future__ import annotations

import shutil
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from nurbscli.io import load_job, write_run_folder  # noqa: E402
from nurbscli.job import run_job  # noqa: E402

# Small pictures: 60 dpi gives 660x390 px figures, a few tens of kB each.
DPI = 60


def main() -> None:
    job = load_job(str(ROOT / "configs/jobs/ffsr_demo.yaml"))
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "demo"
        write_run_folder(run_job(job), str(out), dpi=DPI)
        for png in sorted((out / "plots").glob("*.png")):
            shutil.copyfile(png, ROOT / "docs" / png.name)
            print(f"docs/{png.name}")


if __name__ == "__main__":
    main()
