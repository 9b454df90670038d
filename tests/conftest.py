"""Shared fixtures. Tests import the repository as the package ``lampcap``."""
from __future__ import annotations

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tools"))

from package import load_lampcap  # noqa: E402

load_lampcap()

# Blender tests: isolate Blender's user folders (preferences, extensions) from the machine's.
# Must happen before the first `import bpy`; each test process gets its own folder.
import os  # noqa: E402
import tempfile  # noqa: E402

os.environ.setdefault("BLENDER_USER_RESOURCES", tempfile.mkdtemp(prefix="lampcap-blender-user-"))
