"""Bad input, end to end: the batch script run exactly as a user runs it, and the Capture operator.

Every bad input is a real file (or a real missing one) made by small_takes.make_inputs: the
batch script must exit non-zero with exactly one line on stderr that says what to fix, and write
nothing; the operator must report the same message and leave every datablock as it was.
"""
from __future__ import annotations

import os
import re
import subprocess
import sys

import pytest

bpy = pytest.importorskip("bpy")

from lampcap import lampcap_addon  # noqa: E402

pytestmark = pytest.mark.blender

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
BATCH = os.path.join(ROOT, "lampcap_addon", "batch.py")

#: What the one line on stderr says, per bad input (after "lampcap: error: ").
MESSAGES = {
    "missing": r"absent/front\.mp4: no such file; check the path of the take",
    "not_a_video": r"notes\.mp4: not a video OpenCV can read \(try re-encoding it as H\.264 \.mp4\)",
    # OpenCV's writer closed with no frame: the .avi opens and holds nothing...
    "zero_frames_avi": r"empty_front\.avi: the video has no frames",
    # ...while the .mp4 lacks its index (FFmpeg: "moov atom not found"), so it does not open.
    "zero_frames_mp4": r"empty_front\.mp4: not a video OpenCV can read \(try re-encoding it as "
                       r"H\.264 \.mp4\)",
    "fps_mismatch": r"left_25fps\.mp4 runs at 25 frames/s but front\.mp4 at 20: film all three "
                    r"takes with the same camera settings",
    "size_mismatch": r"right_640x480\.mp4 is 640x480 but front\.mp4 is 320x240: film all three "
                     r"takes with the same camera settings",
    "lamps_unlit": r"front_unlit\.mp4: found 13 of 15 lamps in frame 0; missing: wrist\.L, "
                   r"ankle\.R \(check they are lit, in the frame, and that their colours match "
                   r"the palette\)",
    "black": r"left_black\.mp4: found no lamps in frame 0; is the room dark and are the lamps "
             r"lit\?",
}


def _command(takes, out_dir):
    front, left, right = takes
    return [sys.executable, BATCH, "--", "--front", front, "--left", left, "--right", right,
            "--out", os.path.join(out_dir, "take.blend"),
            "--export", os.path.join(out_dir, "take.bvh"),
            "--report", os.path.join(out_dir, "report.json")]


@pytest.fixture(scope="module")
def batch_runs(bad_inputs, tmp_path_factory):
    """case -> (CompletedProcess, output folder) of `python lampcap_addon/batch.py -- ...`.

    The runs are independent processes, so they run side by side to keep the suite fast.
    """
    runs = {}
    for case in MESSAGES:
        out_dir = str(tmp_path_factory.mktemp(f"out_{case}"))
        process = subprocess.Popen(_command(bad_inputs[case], out_dir), cwd=out_dir, text=True,
                                   stdout=subprocess.PIPE, stderr=subprocess.PIPE)
        runs[case] = (process, out_dir)
    results = {}
    for case, (process, out_dir) in runs.items():
        stdout, stderr = process.communicate(timeout=300)
        results[case] = (subprocess.CompletedProcess(process.args, process.returncode, stdout,
                                                     stderr), out_dir)
    return results


def test_the_good_takes_capture(bad_inputs):
    """The control: every bad input below differs from these takes by one fault. (The batch
    script on good takes is tests/test_batch.py's run on the sample.)"""
    from lampcap.core.pipeline import capture

    result = capture(*bad_inputs["good"])
    assert result.frame_count == 10 and result.fps == 20.0


@pytest.mark.parametrize("case", list(MESSAGES))
def test_bad_input_exits_1_with_one_line_saying_what_to_fix_and_writes_nothing(batch_runs,
                                                                               case):
    result, out_dir = batch_runs[case]
    assert result.returncode == 1, (result.stdout, result.stderr)
    lines = result.stderr.splitlines()
    assert len(lines) == 1, result.stderr
    assert re.fullmatch(r"lampcap: error: \S*" + MESSAGES[case], lines[0]), lines[0]
    assert os.listdir(out_dir) == []  # no .blend, no export, no report


# -- the Capture operator ----------------------------------------------------------------------

_KINDS = ("objects", "meshes", "armatures", "actions", "collections", "materials", "cameras",
          "lights", "images", "scenes")


def _datablocks():
    return {kind: sorted((i.name, i.as_pointer()) for i in getattr(bpy.data, kind))
            for kind in _KINDS}


@pytest.fixture(scope="module", autouse=True)
def registered():
    lampcap_addon.register()
    yield
    lampcap_addon.unregister()


@pytest.fixture
def user_scene():
    """A scene with the user's own things in it: an object (active, selected), a collection, an
    action, and timeline settings, none of which a failed capture may touch."""
    bpy.ops.wm.read_factory_settings(use_empty=True)
    scene = bpy.context.scene
    collection = bpy.data.collections.new("props")
    scene.collection.children.link(collection)
    user = bpy.data.objects.new("chair", bpy.data.meshes.new("chair"))
    collection.objects.link(user)
    bpy.data.actions.new("walk").use_fake_user = True
    bpy.context.view_layer.objects.active = user
    user.select_set(True)
    scene.render.fps, scene.frame_start, scene.frame_end = 24, 10, 100
    return scene


@pytest.mark.parametrize("case, how", [("not_a_video", "EXEC_DEFAULT"),
                                       ("size_mismatch", "EXEC_DEFAULT"),
                                       ("size_mismatch", "INVOKE_DEFAULT")])
def test_operator_reports_bad_input_and_changes_no_datablock(bad_inputs, user_scene, case, how):
    props = user_scene.lampcap
    props.front_path, props.left_path, props.right_path = bad_inputs[case]
    before = _datablocks()
    # bpy.ops turns the operator's ERROR report into a RuntimeError carrying its text.
    with pytest.raises(RuntimeError, match=MESSAGES[case]):
        bpy.ops.lampcap.capture(how)
    assert _datablocks() == before
    scene = bpy.context.scene
    assert (scene.render.fps, scene.frame_start, scene.frame_end) == (24, 10, 100)
    assert bpy.context.active_object.name == "chair" and bpy.context.active_object.select_get()
    assert bpy.context.mode == 'OBJECT'
