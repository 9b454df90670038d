"""Shared fixtures. Tests import the repository as the package ``lampcap``."""
from __future__ import annotations

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tools"))

from package import load_lampcap  # noqa: E402

load_lampcap()
