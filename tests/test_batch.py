"""lampcap_addon/batch.py: headless capture to .blend (+ exports and reports), and its errors."""
from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest
from synthetic_capture import make_capture

bpy = pytest.importorskip("bpy")

from lampcap.core import pipeline  # noqa: E402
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


def test_main_writes_blend_exports_and_reports(tmp_path, monkeypatch):
    capture = make_capture("jj", 24)
    monkeypatch.setattr(pipeline, "capture", lambda *a, **k: capture)
    out = tmp_path / "out" / "jj.blend"
    files = [tmp_path / n for n in ("jj.fbx", "jj.glb", "jj.bvh", "tracks.csv", "joints.csv",
                                    "report.json")]
    argv = ["blender", "-b", "-P", BATCH, "--", *_takes("/videos"), "--out", str(out),
            "--export", str(files[0]), "--export", str(files[1]), "--export", str(files[2]),
            "--tracks", str(files[3]), "--joints", str(files[4]), "--report", str(files[5])]
    assert batch.main(argv) == 0
    assert out.exists() and all(f.exists() and f.stat().st_size > 0 for f in files)
    assert json.loads(files[5].read_text()) == {}
    bpy.ops.wm.open_mainfile(filepath=str(out))
    arm = bpy.data.objects["jj"]
    assert sorted(arm.data.bones.keys()) == sorted(b.name for b in BONES)
    assert arm.animation_data.action.name == "jj_capture"
    scene = bpy.context.scene
    assert (scene.frame_start, scene.frame_end) == (1, 24)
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


def test_missing_video_exits_1_with_one_line_and_no_blend(tmp_path):
    out = tmp_path / "x.blend"
    result = _run("--", *_takes(str(tmp_path)), "--out", str(out))
    assert result.returncode == 1, result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and "front.mp4" in lines[0], result.stderr
    assert not out.exists()


def test_bad_height_is_a_capture_error(tmp_path):
    out = tmp_path / "x.blend"
    result = _run(*_takes(SAMPLE), "--out", str(out), "--height", "17")
    assert result.returncode == 1
    assert "height" in result.stderr and len(result.stderr.strip().splitlines()) == 1
    assert not out.exists()


def test_batch_runs_the_real_pipeline_on_the_sample(tmp_path):
    if not os.path.isfile(os.path.join(SAMPLE, "front.mp4")):
        pytest.skip("no sample takes in sample_blend/jumping_jacks (tools/make_sample.py)")
    out = tmp_path / "jj.blend"
    bvh = tmp_path / "jj.bvh"
    result = _run(*_takes(SAMPLE), "--out", str(out), "--export", str(bvh))
    assert result.returncode == 0, result.stderr
    assert out.exists() and bvh.exists()
    assert "frames at" in result.stdout
