"""The Blender extension: it builds with Blender's own tool, validates, installs and registers.

Installing runs in a fresh process with its own BLENDER_USER_RESOURCES, so the installed
``bl_ext.user_default.lampcap`` never meets the ``lampcap`` package the other tests import.
"""
from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
import zipfile

import pytest

bpy = pytest.importorskip("bpy")

pytestmark = pytest.mark.blender

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BLENDER_EXT = os.path.join(bpy.utils.system_resource('SCRIPTS'), "addons_core", "bl_pkg", "cli",
                           "blender_ext.py")


def _manifest_wheels() -> list[str]:
    import tomllib

    with open(os.path.join(ROOT, "blender_manifest.toml"), "rb") as f:
        return tomllib.load(f)["wheels"]


def _ext(*args):
    return subprocess.run([sys.executable, BLENDER_EXT, *args], capture_output=True, text=True,
                          cwd=ROOT, timeout=300)


@pytest.fixture(scope="module")
def package(tmp_path_factory):
    """The extension zip, built from the repository (wheels downloaded first if missing)."""
    missing = [w for w in _manifest_wheels() if not os.path.isfile(os.path.join(ROOT, w))]
    if missing:
        result = subprocess.run(["make", "-f", "mk/extension.mk", "wheels",
                                 f"PY={sys.executable}"], cwd=ROOT, capture_output=True,
                                text=True, timeout=600)
        assert result.returncode == 0, result.stdout + result.stderr
    out = tmp_path_factory.mktemp("dist") / "lampcap.zip"
    result = _ext("build", "--source-dir", ROOT, "--output-filepath", str(out))
    assert result.returncode == 0, result.stdout + result.stderr
    return out


def test_manifest_validates():
    result = _ext("validate", ROOT)
    assert result.returncode == 0 and "Success" in result.stdout, result.stdout + result.stderr


def test_zip_validates_and_holds_what_an_installed_extension_needs(package):
    result = _ext("validate", str(package))
    assert result.returncode == 0, result.stdout + result.stderr
    names = zipfile.ZipFile(package).namelist()
    for needed in ("blender_manifest.toml", "__init__.py", "core/__init__.py", "core/rig.py",
                   "core/pipeline.py", "lampcap_addon/__init__.py", "lampcap_addon/batch.py",
                   *(w.removeprefix("./") for w in _manifest_wheels())):
        assert needed in names, needed
    for name in names:
        assert not name.startswith(("tests/", "tools/", ".venv/", ".git/", "dist/",
                                    "sample_blend/", "core/synth/")), name
        assert "__pycache__" not in name, name


_INSTALL = textwrap.dedent("""
    import json, os, sys
    import bpy, addon_utils
    out = {}
    result = bpy.ops.extensions.package_install_files(
        filepath=sys.argv[1], repo="user_default", enable_on_install=True)
    out["result"] = sorted(result)
    module = "bl_ext.user_default.lampcap"
    out["enabled"] = module in bpy.context.preferences.addons
    out["panel"] = hasattr(bpy.types, "VIEW3D_PT_lampcap")
    out["category"] = getattr(getattr(bpy.types, "VIEW3D_PT_lampcap", None), "bl_category", "")
    out["operators"] = [hasattr(bpy.ops.lampcap, n) and bool(getattr(bpy.ops.lampcap, n).poll
                        is not None) for n in ("capture", "export")]
    out["scene_props"] = hasattr(bpy.context.scene, "lampcap")
    site = os.path.join(os.environ["BLENDER_USER_RESOURCES"], "extensions", ".local", "lib",
                        "python3.11", "site-packages")
    out["wheels_installed"] = sorted(n for n in ("cv2", "scipy") if os.path.isdir(
        os.path.join(site, n)))

    # The installed extension works on its own: its operator captures the sample's real videos.
    import importlib
    batch = importlib.import_module(module + ".lampcap_addon.batch")
    out["batch_package"] = batch._package().__name__
    props = bpy.context.scene.lampcap
    props.front_path, props.left_path, props.right_path = sys.argv[2:5]
    out["capture"] = sorted(bpy.ops.lampcap.capture())
    out["pipeline"] = sys.modules[module + ".core.pipeline"].__file__.startswith(
        os.path.join(os.environ["BLENDER_USER_RESOURCES"], "extensions"))
    out["bones"] = len(bpy.context.active_object.data.bones)
    out["frame_end"] = bpy.context.scene.frame_end

    addon_utils.disable(module, default_set=True)
    out["panel_after_disable"] = hasattr(bpy.types, "VIEW3D_PT_lampcap")
    out["props_after_disable"] = hasattr(bpy.types.Scene, "lampcap")
    addon_utils.enable(module, default_set=True)
    out["panel_after_enable"] = hasattr(bpy.types, "VIEW3D_PT_lampcap")
    print("RESULT " + json.dumps(out))
    if bpy.app.version < (5, 0, 0):  # see lampcap_addon/batch.py: exit_process
        sys.stdout.flush()
        os._exit(0)
""")


def test_zip_installs_into_a_user_folder_and_registers(package, tmp_path, sample_takes,
                                                      sample_capture):
    env = dict(os.environ, BLENDER_USER_RESOURCES=str(tmp_path / "user"))
    script = tmp_path / "install.py"
    script.write_text(_INSTALL)
    result = subprocess.run(
        [sys.executable, str(script), str(package), *sample_takes],
        capture_output=True, text=True, env=env, cwd=str(tmp_path), timeout=300)
    lines = [ln for ln in result.stdout.splitlines() if ln.startswith("RESULT ")]
    assert result.returncode == 0 and lines, result.stdout[-3000:] + result.stderr[-3000:]
    out = json.loads(lines[-1][len("RESULT "):])
    assert out == {
        "result": ["FINISHED"], "enabled": True, "panel": True, "category": "LampCap",
        "operators": [True, True], "scene_props": True, "wheels_installed": ["cv2", "scipy"],
        "batch_package": "bl_ext.user_default.lampcap", "capture": ["FINISHED"],
        "pipeline": True, "bones": 13, "frame_end": sample_capture.frame_count,
        "panel_after_disable": False, "props_after_disable": False, "panel_after_enable": True,
    }
    installed = tmp_path / "user" / "extensions" / "user_default" / "lampcap"
    assert (installed / "blender_manifest.toml").exists()
    assert not (installed / "tests").exists()
