"""core/files/video.py: a take that is missing, not a video, a folder or empty is named in the
error; frames stream one at a time."""
import pytest

from lampcap.core.errors import VideoError
from lampcap.core.files.video import iter_frames, read_info
from small_takes import black, write_video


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
