"""lampcap_addon/batch.py: headless capture to .blend (+ exports and reports), and its errors.

Bad takes are real files (or real missing ones) made by small_takes.make_inputs: the script must
exit non-zero with exactly one line on stderr that says what to fix, and write nothing.
"""
from __future__ import annotations

import errno
import json
import os
import re
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from small_takes import folder_contents

bpy = pytest.importorskip("bpy")

from lampcap.core import pipeline  # noqa: E402
from lampcap.core.files import plots  # noqa: E402
from lampcap.core.errors import LampcapError  # noqa: E402
from lampcap.core.lamps import BONES  # noqa: E402
from lampcap.core.settings import DEFAULTS, MODES  # noqa: E402
from lampcap.lampcap_addon import batch, export  # noqa: E402

pytestmark = pytest.mark.blender

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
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
    # Only lampcap's own lines: not Blender's 'Info: Saved as "jj.blend.saving.blend"'.
    assert all(line.startswith("lampcap: ") for line in result.stdout.splitlines()), \
        result.stdout
    assert sorted(os.listdir(out.parent)) == ["jj.blend"]  # no temporary file or folder left
    assert out.exists() and all(f.exists() and f.stat().st_size > 0 for f in files)
    # The files hold what core.pipeline.capture computes from the same takes.
    report = json.loads(files[5].read_text())
    assert report["frames"] == frames and report["sync"] == sample_capture.report["sync"]
    # The doubtful stretches (the right take's 4 short ones on the sample): listed, no warning.
    assert report["doubtful"] == sample_capture.report["doubtful"]
    assert [len(report["doubtful"][v]) for v in ("front", "left", "right")] == [0, 0, 4]
    assert "doubtful identity" not in result.stderr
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


def test_ground_contact_is_on_by_default_and_can_be_turned_off():
    args = batch.parse_args(["--front", "f.mp4", "--out", "o.blend"])
    assert (args.ground_contact, args.contact_speed) == (True, 0.25)
    assert (args.ground_contact, args.contact_speed) == (DEFAULTS.ground_contact,
                                                         DEFAULTS.contact_speed)
    args = batch.parse_args(["--front", "f.mp4", "--out", "o.blend", "--no-ground-contact",
                             "--contact-speed", "0.4"])
    assert (args.ground_contact, args.contact_speed) == (False, 0.4)


def test_engine_presets_check_the_export_formats_before_the_capture():
    args = batch.parse_args(["--front", "f.mp4", "--out", "o.blend", "--engine", "unreal",
                             "--export", "a.fbx", "--export", "a.bvh", "--bvh-y-up"])
    assert (args.engine, args.bvh_y_up) == ("unreal", True)
    assert batch.parse_args(["--front", "f.mp4", "--out", "o.blend"]).engine is None
    with pytest.raises(batch.ArgumentError, match=r"--engine godot writes \.glb or \.gltf"):
        batch.parse_args(["--front", "f.mp4", "--out", "o.blend", "--engine", "godot",
                          "--export", "a.fbx"])
    with pytest.raises(batch.ArgumentError, match="invalid choice: 'cry'"):
        batch.parse_args(["--front", "f.mp4", "--out", "o.blend", "--engine", "cry"])


def test_the_options_default_to_cores_settings():
    args = batch.parse_args(["--front", "f.mp4", "--out", "o.blend"])
    assert (args.height, args.mode, args.fov, args.smoothing, args.base_frame) == (
        DEFAULTS.subject_height, DEFAULTS.mode, DEFAULTS.fov_deg, DEFAULTS.smoothing_hz,
        DEFAULTS.base_frame)
    for mode in MODES:
        assert batch.parse_args(["--front", "f.mp4", "--out", "o.blend", "--mode", mode]).mode \
            == mode


def test_bad_height_is_a_capture_error(tmp_path):
    out = tmp_path / "x.blend"
    result = _run(*_takes(SAMPLE), "--out", str(out), "--height", "17")
    assert result.returncode == 1
    assert "height" in result.stderr and len(result.stderr.strip().splitlines()) == 1
    assert not out.exists()


def test_the_usage_in_the_docstring_names_every_option_of_help():
    result = _run("--help")
    assert result.returncode == 0
    options = set(re.findall(r"--[a-z][a-z-]+", result.stdout)) - {"--help"}
    assert set(re.findall(r"--[a-z][a-z-]+", batch.__doc__)) >= options
    assert "--plots DIR" in batch.__doc__ and "--base-frame N" in batch.__doc__


def _one_error_line(result):
    lines = result.stderr.splitlines()
    assert result.returncode == 1 and len(lines) == 1, (result.returncode, result.stderr)
    assert lines[0].startswith("lampcap: error: ")
    return lines[0]


@pytest.mark.parametrize("option, target, message", [
    ("--out", "afile/x.blend", r"--out \S*afile/x\.blend: \S*afile is a file, not a folder"),
    ("--out", "folder.blend", r"--out \S*folder\.blend: is a folder; give a file name"),
    ("--report", "folder", r"--report \S*folder: is a folder; give a file name"),
    ("--tracks", "afile/deeper/t.csv",
     r"--tracks \S*afile/deeper/t\.csv: \S*afile is a file, not a folder"),
    ("--plots", "afile", r"--plots \S*afile: \S*afile is a file, not a folder"),
    ("--report", "/sys/r.json", r"--report /sys/r\.json: cannot write there \(permission denied\)"),
    ("--overlay", "/sys/overlays", r"--overlay /sys/overlays: cannot write there \(permission "
                                   r"denied\)"),
    ("--export", "/sys/x.glb", r"--export /sys/x\.glb: cannot write there \(permission denied\)"),
])
def test_an_output_that_cannot_be_written_is_named_before_the_takes_are_read(
        tmp_path, option, target, message):
    """The takes do not even exist: the outputs are checked first, in one line, and folders
    made on the way to the others (new/deeper) are removed again."""
    if target.startswith("/sys") and not os.path.isdir("/sys"):
        pytest.skip("no /sys")
    (tmp_path / "afile").write_text("a file")
    (tmp_path / "folder.blend").mkdir()
    (tmp_path / "folder").mkdir()
    before = folder_contents(tmp_path)
    out = [] if option == "--out" else ["--out", str(tmp_path / "new" / "x.blend")]
    takes = _takes(str(tmp_path / "no_takes"))
    result = _run(*takes, *out, "--joints", str(tmp_path / "new" / "deeper" / "j.csv"),
                  option, target if target.startswith("/") else str(tmp_path / target))
    assert re.fullmatch("lampcap: error: " + message, _one_error_line(result)), result.stderr
    assert folder_contents(tmp_path) == before


@pytest.fixture
def quick_capture(monkeypatch, sample_capture):
    """batch.main in this process, on the sample's capture instead of tracking it again."""
    monkeypatch.setattr(pipeline, "capture", lambda *args, **kwargs: sample_capture)
    yield
    bpy.ops.wm.read_factory_settings(use_empty=True)


def _main(capfd, *args):
    """batch.main on `args` in this process: a CompletedProcess of its status and output."""
    status = batch.main(["batch.py", *_takes(SAMPLE), *args])
    out, err = capfd.readouterr()
    return subprocess.CompletedProcess(args, status, out, err)


def test_a_failure_while_writing_removes_what_the_run_wrote_and_keeps_older_files(
        tmp_path, capfd, quick_capture, monkeypatch):
    """The disk fills up while the figures are written, after the export and the report: one
    line, exit 1, nothing of this run left, and the report of an earlier run as it was."""
    (tmp_path / "report.json").write_text("an earlier report")

    def full_disk(capture, folder, settings):
        with open(os.path.join(folder, "fig04_threshold.png"), "wb") as handle:
            handle.write(b"half a figure")
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(plots, "write_plots", full_disk)
    before = folder_contents(tmp_path)
    result = _main(capfd, "--out", str(tmp_path / "x.blend"), "--export",
                   str(tmp_path / "x.bvh"), "--report", str(tmp_path / "report.json"),
                   "--overlay", str(tmp_path / "overlays"), "--plots", str(tmp_path / "plots"))
    assert _one_error_line(result) == (f"lampcap: error: --plots {tmp_path / 'plots'}: cannot "
                                       "write it (no space left on device)")
    assert folder_contents(tmp_path) == before


def test_an_exporter_error_with_a_traceback_is_one_short_line_naming_the_file(
        tmp_path, capfd, quick_capture, monkeypatch):
    """Blender puts an exporter's whole traceback in its error: the user gets its last line."""
    def failing(context, armature, path):
        trace = "".join(f'  File "io_scene_gltf2/{i}.py", line {i}, in f{i}\n    x()\n'
                        for i in range(30))
        raise LampcapError(f"{path}: the glTF binary exporter failed: Error: Python: Traceback "
                           f"(most recent call last):\n{trace}PermissionError: [Errno 13] "
                           f"Permission denied: '{path}'\n")

    monkeypatch.setattr(export, "export_armature", failing)
    glb = tmp_path / "x.glb"
    result = _main(capfd, "--out", str(tmp_path / "x.blend"), "--export", str(glb))
    # The path is the user's, not the temporary one the exporter was given.
    assert _one_error_line(result) == (
        f"lampcap: error: {glb}: the glTF binary exporter failed: Error: Python: "
        f"PermissionError: [Errno 13] Permission denied: '{glb}'")
    assert os.listdir(tmp_path) == []


def _cancelled(result, folder, before):
    assert result.returncode == batch.CANCELLED, (result.returncode, result.stderr)
    assert result.stderr.splitlines() == ["lampcap: cancelled; nothing was written"]
    assert folder_contents(folder) == before


def test_ctrl_c_caught_by_an_exporter_still_cancels(tmp_path, capfd, quick_capture,
                                                    monkeypatch):
    """Blender turns a KeyboardInterrupt in an exporter into a RuntimeError, which
    export_armature reports as a LampcapError: the run is cancelled all the same."""
    def interrupted(context, armature, path):
        with open(path, "wb") as handle:
            handle.write(b"half a file")
        try:
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(5)
        except KeyboardInterrupt:
            raise LampcapError(f"{path}: the glTF binary exporter failed: ... KeyboardInterrupt")

    monkeypatch.setattr(export, "export_armature", interrupted)
    (tmp_path / "x.glb").write_text("an earlier export")
    before = folder_contents(tmp_path)
    # Whatever this process had (Python's handler, or SIG_IGN under a shell's background job,
    # as when CI or `make test &` starts it): main() puts it back.
    handler = signal.getsignal(signal.SIGINT)
    result = _main(capfd, "--out", str(tmp_path / "x.blend"), "--export", str(tmp_path / "x.glb"),
                   "--report", str(tmp_path / "new" / "report.json"))
    _cancelled(result, tmp_path, before)
    assert signal.getsignal(signal.SIGINT) is handler


def _interrupt_once(args, ready):
    """Run the batch script on the sample with `args`; send it SIGINT when ready() is true."""
    process = subprocess.Popen([sys.executable, BATCH, *_takes(SAMPLE), *args], text=True,
                               stdout=subprocess.PIPE, stderr=subprocess.PIPE, cwd=ROOT)
    deadline = time.monotonic() + 120
    while not ready() and process.poll() is None and time.monotonic() < deadline:
        time.sleep(0.005)
    process.send_signal(signal.SIGINT)
    out, err = process.communicate(timeout=300)
    return subprocess.CompletedProcess(process.args, process.returncode, out, err)


@pytest.mark.parametrize("when", ["starting", "writing overlays"])
def test_ctrl_c_cancels_in_one_line_with_status_130_and_leaves_nothing(tmp_path, when):
    """Ctrl+C as soon as the outputs are checked (Blender and numpy are being imported: an
    import cut short used to crash bpy 5.0 or fail on numpy.matrix), or while the overlay
    videos are written (after the exports and the report)."""
    (tmp_path / "x.blend").write_text("an earlier capture")
    before = folder_contents(tmp_path)
    overlays = tmp_path / "overlays"

    def ready():
        if when == "starting":
            return any(n.startswith(".lampcap-") for n in os.listdir(tmp_path))
        return any(files for _, _, files in os.walk(overlays))

    result = _interrupt_once([
        "--out", str(tmp_path / "x.blend"), "--export", str(tmp_path / "x.fbx"), "--export",
        str(tmp_path / "x.glb"), "--report", str(tmp_path / "r.json"), "--overlay",
        str(overlays)], ready)
    _cancelled(result, tmp_path, before)


def test_front_only_says_on_stderr_that_it_does_not_use_the_side_takes(tmp_path):
    result = _run(*_takes(SAMPLE), "--mode", "front_only", "--out", str(tmp_path / "x.blend"))
    assert result.returncode == 0, result.stderr
    assert result.stderr.splitlines() == [
        "lampcap: warning: --left and --right not used: the front_only mode uses only the "
        "front take"]
    assert "warning" not in result.stdout


# -- bad takes --------------------------------------------------------------------------------

#: What the one line on stderr says, per bad input (after "lampcap: error: ").
MESSAGES = {
    "missing": r"absent/front\.mp4: no such file; check the path of the take",
    "not_a_video": r"notes\.mp4: not a video OpenCV can read \(try re-encoding it as H\.264 "
                   r"\.mp4\)",
    # OpenCV's writer closed with no frame: the .avi opens and holds nothing...
    "zero_frames_avi": r"empty_front\.avi: the video has no frames",
    # ...while the .mp4 lacks its index (FFmpeg: "moov atom not found"), so it does not open.
    "zero_frames_mp4": r"empty_front\.mp4: not a video OpenCV can read \(try re-encoding it as "
                       r"H\.264 \.mp4\)",
    "fps_mismatch": r"left_25fps\.mp4 runs at 25 frames/s but front\.mp4 at 20: film all three "
                    r"takes with the same camera settings",
    "size_mismatch": r"right_640x480\.mp4 is 640x480 but front\.mp4 is 320x240: film all three "
                     r"takes with the same camera settings",
    "lamps_unlit": r"front_unlit\.mp4: found 13 of 15 lamps in the take; never seen: wrist\.L, "
                   r"ankle\.R \(check they are lit, in the frame, and that their colours match "
                   r"the palette\)",
    "black": r"left_black\.mp4: found no lamps in its first 10 frames; is the room dark and are "
             r"the lamps "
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
    script on good takes is the run on the sample above.)"""
    result = pipeline.capture(*bad_inputs["good"])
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
