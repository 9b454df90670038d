"""Shared fixtures. Tests import the repository as the package ``lampcap``."""
from __future__ import annotations

import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tools"))

from package import load_lampcap  # noqa: E402

load_lampcap()

# Blender tests: isolate Blender's user folders (preferences, extensions) from the machine's.
# Must happen before the first `import bpy`; each test process gets its own folder.
import atexit  # noqa: E402
import os  # noqa: E402
import shutil  # noqa: E402
import tempfile  # noqa: E402


def _session_folder(variable: str, prefix: str) -> None:
    """Point `variable` at a new temporary folder, removed when the test process ends, unless
    the caller set it (a folder of theirs is left alone)."""
    if variable not in os.environ:
        folder = tempfile.mkdtemp(prefix=prefix)
        atexit.register(shutil.rmtree, folder, ignore_errors=True)
        os.environ[variable] = folder


_session_folder("BLENDER_USER_RESOURCES", "lampcap-blender-user-")
# The add-on's track cache (core/cache.py) goes to a folder of the test session, not the user's.
_session_folder("LAMPCAP_CACHE_DIR", "lampcap-cache-")

#: The committed sample: three takes of CMU jumping jacks and their truth (tools/make_sample.py).
SAMPLE = ROOT / "sample_blend" / "jumping_jacks"


@pytest.fixture(scope="session")
def sample_takes() -> tuple[str, str, str]:
    """Paths of the sample's front, left and right takes."""
    return tuple(str(SAMPLE / f"{view}.mp4") for view in ("front", "left", "right"))


@pytest.fixture(scope="session")
def sample_capture(sample_takes):
    """The real capture of the sample (core.pipeline.capture, default settings), computed once
    per test session: what every Blender-side test that needs a pipeline result compares with."""
    from lampcap.core.pipeline import capture

    return capture(*sample_takes)


@pytest.fixture(scope="session")
def bad_inputs(tmp_path_factory) -> dict[str, tuple[str, str, str]]:
    """Small real takes (10 frames, 320x240), good and bad: see small_takes.make_inputs."""
    from small_takes import make_inputs

    return make_inputs(tmp_path_factory.mktemp("takes"))


# bpy 4.2 and 4.5 as modules can crash (4.2) or hang (4.5) in Blender's own C++ teardown after
# the interpreter has finished (see lampcap_addon/batch.py: exit_process). Once pytest has
# written its summary, such a session ends without that teardown, with pytest's exit status.
def pytest_sessionfinish(session, exitstatus):
    session.config._lampcap_exitstatus = int(exitstatus)


@pytest.hookimpl(trylast=True)
def pytest_unconfigure(config):
    bpy = sys.modules.get("bpy")
    status = getattr(config, "_lampcap_exitstatus", None)
    if bpy is not None and status is not None and bpy.app.version < (5, 0, 0):
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(status)
