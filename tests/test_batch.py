"""lampcap_addon/batch.py: headless capture to .blend (+ exports and reports), and its errors."""
from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest

bpy = pytest.importorskip("bpy")

from lampcap.core.lamps import BONES  # noqa: E402
from lampcap.lampcap_addon import batch  # noqa: E402

pytestmark = pytest.mark.blender

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BATCH = os.path.join(ROOT, "lampcap_addon", "batch.py")
SAMPLE = os.path.join(ROOT, "sample_blend", "jumping_jacks")


def _run(*args, cwd=None):
    """python lampcap_addon/batch.py ARGS in a fresh process (as a user would run it)."""
    return subprocess.run([sys.executable, BATCH, *args], capture_output=True, text=True,
                          cwd=cwd or ROOT, timeout=300)


def _takes(folder):
    return ["--front", os.path.join(folder, "front.mp4"), "--left",
            os.path.join(folder, "left.mp4"), "--right", os.path.join(folder, "right.mp4")]


def test_batch_writes_blend_exports_and_reports_from_the_real_sample(tmp_path, sample_capture):
    """The user's command on the committed sample: the real pipeline, every output, one run."""
    out = tmp_path / "out" / "jj.blend"
    files = [tmp_path / n for n in ("jj.fbx", "jj.glb", "jj.bvh", "tracks.csv", "joints.csv",
                                    "report.json")]
    result = _run("--", *_takes(SAMPLE), "--out", str(out), "--export", str(files[0]),
                  "--export", str(files[1]), "--export", str(files[2]), "--tracks", str(files[3]),
                  "--joints", str(files[4]), "--report", str(files[5]))
    assert result.returncode == 0, result.stderr
    frames = sample_capture.frame_count
    assert f"jumping_jacks: {frames} frames at 20 fps keyed into jumping_jacks_capture" in \
        result.stdout
    assert out.exists() and all(f.exists() and f.stat().st_size > 0 for f in files)
    # The files hold what core.pipeline.capture computes from the same takes.
    report = json.loads(files[5].read_text())
    assert report["frames"] == frames and report["sync"] == sample_capture.report["sync"]
    rows = np.loadtxt(files[4], delimiter=",", skiprows=1, usecols=(2, 3, 4))
    np.testing.assert_allclose(rows.reshape(frames, 15, 3), sample_capture.joints, atol=1e-5)
    assert len(files[3].read_text().splitlines()) == 1 + sum(
        t.xy.shape[0] * 15 for t in sample_capture.tracks.values())
    bpy.ops.wm.open_mainfile(filepath=str(out))
    arm = bpy.data.objects["jumping_jacks"]
    assert sorted(arm.data.bones.keys()) == sorted(b.name for b in BONES)
    assert arm.animation_data.action.name == "jumping_jacks_capture"
    scene = bpy.context.scene
    assert (scene.frame_start, scene.frame_end) == (1, frames)
    assert [o.name for o in bpy.data.objects if o.type not in ('ARMATURE', 'MESH')] == []
    bpy.ops.wm.read_factory_settings(use_empty=True)


def test_arguments_after_double_dash_or_all_of_them():
    assert batch.script_args(["blender", "-b", "-P", "x.py", "--", "--out", "a"]) == \
        ["--out", "a"]
    assert batch.script_args(["batch.py", "--out", "a"]) == ["--out", "a"]


@pytest.mark.parametrize("args, message", [
    (["--left", "l.mp4", "--right", "r.mp4", "--out", "x.blend"], "--front"),
    ([*_takes("."), "--out", "x.fbx"], r"must be a \.blend file"),
    ([*_takes("."), "--out", "x.blend", "--export", "x.obj"], r"\.fbx, \.glb, \.gltf, \.bvh"),
    ([*_takes("."), "--out", "x.blend", "--height", "tall"], "--height"),
])
def test_bad_arguments_exit_2_with_one_line(tmp_path, args, message):
    result = _run(*args, cwd=str(tmp_path))
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("lampcap: error:")
    assert pytest.importorskip("re").search(message, lines[0])
    assert not (tmp_path / "x.blend").exists()


def test_bad_height_is_a_capture_error(tmp_path):
    out = tmp_path / "x.blend"
    result = _run(*_takes(SAMPLE), "--out", str(out), "--height", "17")
    assert result.returncode == 1
    assert "height" in result.stderr and len(result.stderr.strip().splitlines()) == 1
    assert not out.exists()
