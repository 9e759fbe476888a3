"""A long fuzz campaign of the files and the command line: tests/test_fuzz_files.py with many more examples.

    python validation/fuzz_files.py [EXAMPLES]      # default 2000 per property (about 2 minutes on 2 cores)

Same properties as the suite's run (no traceback; exit code 2 with one line for bad input; strict
JSON; result files that always parse; no resume that loses or duplicates a row), with
``GG_FUZZ_EXAMPLES`` raised.  Exits with pytest's code.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def main(examples: int = 2000) -> int:
    env = {**os.environ, "GG_FUZZ_EXAMPLES": str(examples)}
    return subprocess.call([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider",
                            str(ROOT / "tests" / "test_fuzz_files.py")], cwd=ROOT, env=env)


if __name__ == "__main__":
    sys.exit(main(int(sys.argv[1]) if len(sys.argv) > 1 else 2000))
