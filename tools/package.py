"""Load this repository as the package ``lampcap`` (its folder name may be anything)."""
from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def load_lampcap():
    """Import the repository root as ``lampcap`` and return it (idempotent)."""
    if "lampcap" in sys.modules:
        return sys.modules["lampcap"]
    spec = importlib.util.spec_from_file_location(
        "lampcap", ROOT / "__init__.py", submodule_search_locations=[str(ROOT)])
    module = importlib.util.module_from_spec(spec)
    sys.modules["lampcap"] = module
    spec.loader.exec_module(module)
    return module
