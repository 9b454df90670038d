"""The Blender extension: it builds with Blender's own tool, validates, installs and registers.

Installing runs in a fresh process with its own BLENDER_USER_RESOURCES, so the installed
``bl_ext.user_default.lampcap`` never meets the ``lampcap`` package the other tests import.
"""
from __future__ import annotations

import json
import os
import shutil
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


def _manifest() -> dict:
    import tomllib

    with open(os.path.join(ROOT, "blender_manifest.toml"), "rb") as f:
        return tomllib.load(f)


def _manifest_wheels() -> list[str]:
    return _manifest()["wheels"]


def _wheel_tags(wheel: str) -> tuple[str, str, str]:
    """A wheel file's Python, ABI and platform tags (name-version-python-abi-platform.whl)."""
    return tuple(os.path.basename(wheel).removesuffix(".whl").split("-")[-3:])


#: Each platform the manifest may list, and whether a wheel's platform tag belongs to it.
PLATFORM_OF_TAG = {
    "linux-x64": lambda tag: tag.startswith("manylinux") and tag.endswith("_x86_64"),
    "windows-x64": lambda tag: tag == "win_amd64",
    "windows-arm64": lambda tag: tag == "win_arm64",
    "macos-arm64": lambda tag: tag.startswith("macosx_") and tag.endswith("_arm64"),
    "macos-x64": lambda tag: tag.startswith("macosx_") and tag.endswith("_x86_64"),
}

#: The Python of each supported Blender: 4.2 LTS to 5.0 run CPython 3.11, 5.1 and later 3.13.
BLENDER_PYTHONS = ("cp311", "cp313")


def _wheels_of(platform: str) -> list[str]:
    return [w for w in _manifest_wheels() if PLATFORM_OF_TAG[platform](_wheel_tags(w)[2])]


def _ext(*args, cwd=ROOT):
    return subprocess.run([sys.executable, BLENDER_EXT, *args], capture_output=True, text=True,
                          cwd=cwd, timeout=300)


_SKIP_COPY = shutil.ignore_patterns(".git", ".venv*", "dist", "out", "bench", "wheels", "tests",
                                    "tools", "sample_blend", "docs", "__pycache__", "*.pyc",
                                    ".pytest_cache")


def _stage(folder, platforms, wheel_maker):
    """A copy of the extension's source in `folder` whose manifest lists only `platforms` and
    their wheels, the wheels made by wheel_maker(repo path, staged path)."""
    shutil.copytree(ROOT, folder, ignore=_SKIP_COPY)
    wheels = [w for p in platforms for w in _wheels_of(p)]
    for wheel in wheels:
        wheel_maker(os.path.join(ROOT, wheel), os.path.join(folder, wheel))
    text = open(os.path.join(ROOT, "blender_manifest.toml")).read()
    start = text.index("platforms = [")
    end = text.index("]", text.index("wheels = [")) + 1
    listed = ",\n".join(f'  "{w}"' for w in wheels)
    text = text[:start] + f"platforms = {json.dumps(platforms)}\nwheels = [\n{listed},\n]" \
        + text[end:]
    with open(os.path.join(folder, "blender_manifest.toml"), "w") as f:
        f.write(text)
    return folder


def _copy_wheel(src, dst):
    os.makedirs(os.path.dirname(dst), exist_ok=True)
    shutil.copy(src, dst)


def _stub_wheel(src, dst):
    """A tiny stand-in with the real wheel's file name (what splitting goes by)."""
    os.makedirs(os.path.dirname(dst), exist_ok=True)
    with zipfile.ZipFile(dst, "w") as z:
        z.writestr("stub.txt", os.path.basename(src))


@pytest.fixture(scope="module")
def package(tmp_path_factory):
    """The linux-x64 extension zip, built by Blender's tool from the repository's source with
    the real linux wheels (downloaded first if missing). The other platforms' wheels are not
    needed for it: `make dist` builds all four (and test_split_platforms checks the split)."""
    missing = [w for w in _wheels_of("linux-x64") if not os.path.isfile(os.path.join(ROOT, w))]
    if missing:
        result = subprocess.run(["make", "-f", "mk/extension.mk",
                                 *(w.removeprefix("./") for w in missing),
                                 f"PY={sys.executable}"], cwd=ROOT, capture_output=True,
                                text=True, timeout=600)
        assert result.returncode == 0, result.stdout + result.stderr
    source = _stage(str(tmp_path_factory.mktemp("src") / "lampcap"), ["linux-x64"], _copy_wheel)
    out = tmp_path_factory.mktemp("dist") / "lampcap.zip"
    result = _ext("build", "--source-dir", source, "--output-filepath", str(out), cwd=source)
    assert result.returncode == 0, result.stdout + result.stderr
    return out


def test_manifest_validates():
    result = _ext("validate", ROOT)
    assert result.returncode == 0 and "Success" in result.stdout, result.stdout + result.stderr


def test_zip_validates_and_holds_what_an_installed_extension_needs(package):
    result = _ext("validate", str(package))
    assert result.returncode == 0, result.stdout + result.stderr
    names = zipfile.ZipFile(package).namelist()
    for needed in ("blender_manifest.toml", "__init__.py", "core/__init__.py", "core/rig/pose.py",
                   "core/pipeline.py", "core/files/cache.py", "core/rig/retarget.py",
                   "lampcap_addon/__init__.py", "lampcap_addon/batch.py",
                   "lampcap_addon/retargeting.py", "lampcap_addon/presets/rigify.json",
                   "lampcap_addon/presets/mixamo.json",
                   *(w.removeprefix("./") for w in _wheels_of("linux-x64"))):
        assert needed in names, needed
    for name in names:
        assert not name.startswith(("tests/", "tools/", ".venv", ".git/", "dist/", "docs/",
                                    "sample_blend/", "core/synth/")), name
        assert "__pycache__" not in name, name


_INSTALL = textwrap.dedent("""
    import importlib.machinery, json, os, sys
    site = os.path.join(os.environ["BLENDER_USER_RESOURCES"], "extensions", ".local", "lib",
                        "python{}.{}".format(*sys.version_info[:2]), "site-packages")


    class OnlyTheExtensionsWheels:
        \"\"\"cv2 and scipy as in a real Blender, which has neither: only from the folder
        Blender unpacks the extension's wheels into (and the folders under it that cv2 puts on
        sys.path for its binary), not from this venv's site-packages.\"\"\"

        def find_spec(self, name, path=None, target=None):
            if name not in ("cv2", "scipy"):
                return None
            inside = [p for p in sys.path if p == site or p.startswith(site + os.sep)]
            spec = importlib.machinery.PathFinder.find_spec(name, inside)
            if spec is None:
                raise ModuleNotFoundError(f"{name} is not in the extension's wheels", name=name)
            return spec


    sys.meta_path.insert(0, OnlyTheExtensionsWheels())
    import bpy, addon_utils
    out = {}
    # The commands the extension registers for `blender --command ID ...`: the bpy module has no
    # command line, so they are run below the way Blender runs them, execute(arguments) -> status.
    commands = {}
    register_cli_command = bpy.utils.register_cli_command


    def recording_register_cli_command(command_id, execute):
        commands[command_id] = execute
        return register_cli_command(command_id, execute)


    bpy.utils.register_cli_command = recording_register_cli_command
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
    out["preferences_height"] = round(
        bpy.context.preferences.addons[module].preferences.subject_height, 2)
    out["wheels_installed"] = sorted(n for n in ("cv2", "scipy") if os.path.isdir(
        os.path.join(site, n)))
    # OpenCV and SciPy import from the extension's own wheels and run their compiled code.
    import cv2, numpy
    from scipy.optimize import linear_sum_assignment
    from scipy.signal import butter
    import scipy
    out["imported_from_wheels"] = [m.__file__.startswith(site + os.sep) for m in (cv2, scipy)]
    out["versions"] = [cv2.__version__, scipy.__version__]
    out["compiled_code_runs"] = [
        int(cv2.countNonZero(numpy.eye(3, dtype=numpy.uint8))),
        linear_sum_assignment([[1.0, 0.0], [0.0, 1.0]])[1].tolist(), len(butter(2, 0.5)[0])]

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
    cache = bpy.utils.extension_path_user(module, path="cache")
    out["cached_in_user_folder"] = len([n for n in os.listdir(cache) if n.endswith(".npz")]) \
        if os.path.isdir(cache) else 0

    # `blender --command lampcap ...` (the installed batch script): the same options and exit
    # statuses as lampcap_addon/batch.py.
    out["commands"] = sorted(commands)
    if "lampcap" in commands:
        blend = os.path.join(os.getcwd(), "command.blend")
        front, left, right = sys.argv[2:5]
        out["command_status"] = [
            commands["lampcap"](["--front", front, "--left", left, "--right", right,
                                 "--out", blend]),
            commands["lampcap"](["--front", front])]
        out["command_wrote"] = os.path.isfile(blend)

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


def _wheel_versions() -> list[str]:
    """The OpenCV and SciPy versions the linux-x64 zip carries for this Python."""
    python = "cp{}{}".format(*sys.version_info[:2])
    versions = {}
    for wheel in _wheels_of("linux-x64"):
        name, version = os.path.basename(wheel).split("-")[:2]
        if _wheel_tags(wheel)[0] in (python, "cp37"):
            versions[name] = version
    opencv = versions["opencv_contrib_python_headless"]
    return [opencv.rsplit(".", 1)[0], versions["scipy"]]  # cv2 reports 4.11.0, not 4.11.0.86


@pytest.fixture(scope="module")
def installed(package, tmp_path_factory, sample_takes):
    """What _INSTALL saw: the linux-x64 zip installed with Blender's own operator into a fresh
    user folder, enabled, used, disabled and enabled again; and that user folder."""
    folder = tmp_path_factory.mktemp("install")
    env = dict(os.environ, BLENDER_USER_RESOURCES=str(folder / "user"))
    script = folder / "install.py"
    script.write_text(_INSTALL)
    result = subprocess.run(
        [sys.executable, str(script), str(package), *sample_takes],
        capture_output=True, text=True, env=env, cwd=str(folder), timeout=300)
    lines = [ln for ln in result.stdout.splitlines() if ln.startswith("RESULT ")]
    assert result.returncode == 0 and lines, result.stdout[-3000:] + result.stderr[-3000:]
    return json.loads(lines[-1][len("RESULT "):]), folder / "user"


def test_zip_installs_into_a_user_folder_and_registers(installed, sample_capture):
    out, user = installed
    seen = {k: v for k, v in out.items()
            if k not in ("cached_in_user_folder", "commands", "command_status", "command_wrote")}
    assert seen == {
        "result": ["FINISHED"], "enabled": True, "panel": True, "category": "LampCap",
        "operators": [True, True], "scene_props": True, "preferences_height": 1.7,
        "wheels_installed": ["cv2", "scipy"], "imported_from_wheels": [True, True],
        "versions": _wheel_versions(), "compiled_code_runs": [3, [1, 0], 3],
        "batch_package": "bl_ext.user_default.lampcap", "capture": ["FINISHED"],
        "pipeline": True, "bones": 13, "frame_end": sample_capture.frame_count,
        "panel_after_disable": False, "props_after_disable": False, "panel_after_enable": True,
    }
    extension = user / "extensions" / "user_default" / "lampcap"
    assert (extension / "blender_manifest.toml").exists()
    assert not (extension / "tests").exists()


# Issue 16 asks both of lampcap_addon/; strict, so each marker must go when its feature lands.
def test_the_installed_extension_caches_in_its_user_folder(installed):
    """With no cache folder set, the tracks of an unsaved file's capture go under
    bpy.utils.extension_path_user(__package__, path="cache"), one file per take and one per
    side take's second pass (tracking.second_pass)."""
    assert installed[0]["cached_in_user_folder"] == 5


def test_the_installed_extension_runs_headless_as_blender_command_lampcap(installed):
    """bpy.utils.register_cli_command("lampcap", ...): a capture exits 0 and writes its .blend;
    missing takes are bad arguments, 2, as in lampcap_addon/batch.py."""
    out = installed[0]
    assert out["commands"] == ["lampcap"]
    assert out["command_status"] == [0, 2] and out["command_wrote"]


def test_the_manifest_lists_wheels_for_every_blender_python_and_only_files_permission():
    """Each platform has OpenCV's abi3 wheel and a SciPy wheel for each Python of the supported
    Blenders; every wheel belongs to exactly one listed platform."""
    manifest = _manifest()
    assert manifest["platforms"] == ["linux-x64", "windows-x64", "macos-arm64", "macos-x64"]
    assert sorted(w for p in manifest["platforms"] for w in _wheels_of(p)) == \
        sorted(manifest["wheels"])
    for platform in manifest["platforms"]:
        tags = sorted((os.path.basename(w).split("-")[0], *_wheel_tags(w)[:2])
                      for w in _wheels_of(platform))
        assert tags == [("opencv_contrib_python_headless", "cp37", "abi3"),
                        *(("scipy", python, python) for python in BLENDER_PYTHONS)], platform
    assert list(manifest["permissions"]) == ["files"]
    assert "blender_version_max" not in manifest


def test_split_platforms_builds_one_zip_per_platform_with_only_its_wheels(tmp_path):
    """`make dist`'s build (--split-platforms) on the real manifest; stand-in wheels with the
    real names keep the test small (the real ones are ~360 MB)."""
    platforms = _manifest()["platforms"]
    source = _stage(str(tmp_path / "src"), platforms, _stub_wheel)
    out = tmp_path / "dist"
    out.mkdir()
    result = _ext("build", "--source-dir", source, "--output-dir", str(out),
                  "--split-platforms", cwd=source)
    assert result.returncode == 0, result.stdout + result.stderr
    version = _manifest()["version"]
    zips = sorted(p.name for p in out.iterdir())
    assert zips == sorted(f"lampcap-{version}-{p.replace('-', '_')}.zip" for p in platforms)
    for platform in platforms:
        with zipfile.ZipFile(out / f"lampcap-{version}-{platform.replace('-', '_')}.zip") as z:
            wheels = sorted(n for n in z.namelist() if n.endswith(".whl"))
            assert wheels == sorted(w.removeprefix("./") for w in _wheels_of(platform))
            import tomllib

            inner = tomllib.loads(z.read("blender_manifest.toml").decode())
            generated = inner["build"]["generated"]  # what Blender reads for this zip
            assert generated["platforms"] == [platform]
            assert sorted(generated["wheels"]) == sorted(_wheels_of(platform))
            assert "lampcap_addon/capture_ops.py" in z.namelist()
