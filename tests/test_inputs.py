"""Bad input to core: every error names the file and says what to fix."""
import json

import cv2
import numpy as np
import pytest

from lampcap.core.errors import LampsNotFoundError, PaletteError, TakeMismatchError, VideoError
from lampcap.core.palette import load_palette, save_palette
from lampcap.core.pipeline import capture
from lampcap.core.lamps import DEFAULT_PALETTE
from lampcap.core.video import iter_frames, read_info


def write_video(path, frames, fps=20.0, size=(320, 240)):
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), fps, size)
    for frame in frames:
        writer.write(frame)
    writer.release()
    return str(path)


def black(n=5, size=(320, 240)):
    return [np.zeros((size[1], size[0], 3), np.uint8) for _ in range(n)]


def test_missing_file(tmp_path):
    with pytest.raises(VideoError, match=r"nope\.mp4: no such file"):
        read_info(str(tmp_path / "nope.mp4"))


def test_not_a_video(tmp_path):
    path = tmp_path / "notes.mp4"
    path.write_text("these are not frames")
    with pytest.raises(VideoError, match="not a video OpenCV can read"):
        read_info(str(path))


def test_folder_is_not_a_video(tmp_path):
    with pytest.raises(VideoError, match="is a folder"):
        read_info(str(tmp_path))


def test_zero_frames(tmp_path):
    path = write_video(tmp_path / "empty.avi", [])
    with pytest.raises(VideoError, match="(no frames|not a video)"):
        read_info(path)


def test_info_and_streaming(tmp_path):
    path = write_video(tmp_path / "five.avi", black(5, (160, 120)), fps=25.0, size=(160, 120))
    info = read_info(path)
    assert (info.fps, info.width, info.height, info.frame_count) == (25.0, 160, 120, 5)
    frames = iter_frames(path)
    assert next(frames).shape == (120, 160, 3)       # a generator: one frame at a time
    assert sum(1 for _ in frames) == 4


def test_black_video_names_the_take(tmp_path):
    path = write_video(tmp_path / "front.avi", black())
    with pytest.raises(LampsNotFoundError, match=r"front\.avi: found no lamps in frame 0"):
        capture(path, path, path)


def test_mismatched_fps(tmp_path):
    a = write_video(tmp_path / "a.avi", black(), fps=20.0)
    b = write_video(tmp_path / "b.avi", black(), fps=30.0)
    with pytest.raises(TakeMismatchError, match=r"b\.avi runs at 30 frames/s but a\.avi at 20"):
        capture(a, a, b)


def test_mismatched_size(tmp_path):
    a = write_video(tmp_path / "a.avi", black(), size=(320, 240))
    b = write_video(tmp_path / "b.avi", black(size=(640, 480)), size=(640, 480))
    with pytest.raises(TakeMismatchError, match=r"b\.avi is 640x480 but a\.avi is 320x240"):
        capture(a, b, a)


def test_palette_round_trip_and_errors(tmp_path):
    palette = {**DEFAULT_PALETTE, "head": 12.5}
    path = tmp_path / "mine.json"
    save_palette(palette, str(path))
    assert load_palette(str(path)) == palette
    partial = tmp_path / "partial.json"
    partial.write_text(json.dumps({"wrist.L": 400}))
    assert load_palette(str(partial))["wrist.L"] == 40.0
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"hand.L": 10}))
    with pytest.raises(PaletteError, match="unknown lamps hand.L"):
        load_palette(str(bad))
    bad.write_text("{not json")
    with pytest.raises(PaletteError, match="not a readable JSON palette"):
        load_palette(str(bad))
    with pytest.raises(PaletteError, match="palette file not found"):
        load_palette(str(tmp_path / "none.json"))
