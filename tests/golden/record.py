"""Re-record the golden corpus: ``.venv/bin/python tests/golden/record.py``.

Run it only when an output changes on purpose, and say why in the commit.
"""

from __future__ import annotations

import json
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from harness import GOLDEN, run_corpus  # noqa: E402


def main() -> None:
    with tempfile.TemporaryDirectory() as tmp:
        records = run_corpus(Path(tmp))
    GOLDEN.write_text(json.dumps(records, indent=1, sort_keys=True) + "\n")
    print(f"recorded {len(records)} cases into {GOLDEN}")


if __name__ == "__main__":
    main()
