"""Import the scripts of validation/ under unique module names, for their smoke tests."""

import importlib.util
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1] / "validation"


def load(case: str, script: str = "run.py"):
    """The module ``validation/<case>/<script>``."""
    path = ROOT / case / script
    spec = importlib.util.spec_from_file_location(f"validation_{case}_{path.stem}", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module
