"""Takes tracked at once share the machine's cores; tracking goes on after the opening."""
import dataclasses

import numpy as np
import pytest

from lampcap.core.files.video import read_info
from lampcap.core.settings import Settings
from lampcap.core.tracking import views
from lampcap.core.tracking.opening import read_opening
from lampcap.core.values import VideoInfo
from tests.small_takes import write_take


def test_each_take_decodes_on_its_share_of_the_cores(monkeypatch):
    for cores, takes, threads in ((2, 1, 2), (1, 1, 1), (4, 2, 2), (8, 1, 8), (8, 3, 2),
                                  (2, 3, 1)):
        monkeypatch.setattr(views, "_cores", lambda cores=cores: cores)
        assert views.decoder_threads(takes) == threads


def test_tracking_goes_on_with_the_openings_decoder_or_decodes_the_opening_again(tmp_path):
    path = write_take(tmp_path / "front.mp4", "front", frames=60, fps=10.0)
    info, settings = read_info(str(path)), Settings()
    kept = read_opening(info, "front", settings)
    again = dataclasses.replace(read_opening(info, "front", settings), rest=None)
    assert kept.rest is not None and len(kept.detections) == 40    # 4 s at 10 frames/s
    with_rest, _ = views.track_take(info, "front", settings, opening=kept)
    reopened, _ = views.track_take(info, "front", settings, opening=again)
    assert with_rest.xy.shape == (60, 15, 2)
    np.testing.assert_array_equal(with_rest.state, reopened.state)
    np.testing.assert_array_equal(with_rest.xy, reopened.xy)


def test_the_takes_tracked_first_and_those_within_the_budget_keep_their_decoders():
    def infos(*sizes):
        return [VideoInfo(path="x.mp4", fps=20.0, width=w, height=h, frame_count=10)
                for w, h in sizes]

    hd, uhd = (1920, 1080), (3840, 2160)
    assert views.kept_decoders(infos(hd, hd, hd), 1) == [True, True, True]
    assert views.kept_decoders(infos(uhd, uhd, uhd), 1) == [False, False, True]
    assert views.kept_decoders(infos(uhd, uhd, uhd), 2) == [False, True, True]
    assert views.kept_decoders(infos(hd, uhd), 1) == [False, True]


def test_a_take_tracked_again_from_its_reading_is_tracked_as_from_its_video(sample_takes):
    info, settings = read_info(sample_takes[1]), Settings()
    reading = views.Reading()
    first, _ = views.track_take(info, "left", settings, reading=reading)
    assert reading.complete
    assert len(reading.opening.detections) + len(reading.later) == len(first.xy)
    # Replayed (nothing decoded: the path is gone) and decoded again: the same tracks.
    gone = VideoInfo(**{**info.__dict__, "path": "/nonexistent/left.mp4"})
    again, _ = views.track_take(gone, "left", settings, reading=reading)
    decoded, _ = views.track_take(info, "left", settings)
    for track in (again, decoded):
        assert np.array_equal(track.xy, first.xy, equal_nan=True)
        assert np.array_equal(track.state, first.state)


def test_small_takes_are_tracked_with_the_short_switch_interval_and_large_ones_not(
        tmp_path, monkeypatch):
    """Up to QUICK_SWITCH_PIXELS the GIL switch interval is stream.SWITCH_INTERVAL while the take
    is tracked (seen from the progress calls, in the worker thread); above, Python's own. The
    interval before comes back afterwards."""
    import sys

    from lampcap.core.files import stream

    path = write_take(tmp_path / "front.mp4", "front", frames=50, fps=10.0)
    info = read_info(str(path))
    seen = []
    before = sys.getswitchinterval()
    try:
        sys.setswitchinterval(0.005)
        for limit in (info.width * info.height, info.width * info.height - 1):
            monkeypatch.setattr(views, "QUICK_SWITCH_PIXELS", limit)
            seen.clear()
            tracks, _, _ = views.track_views({"front": info}, Settings(),
                                             lambda *_: seen.append(sys.getswitchinterval()))
            assert tracks["front"].xy.shape == (50, 15, 2) and seen
            want = stream.SWITCH_INTERVAL if limit >= info.width * info.height else 0.005
            assert np.allclose(seen, want, atol=1e-5)
            assert sys.getswitchinterval() == pytest.approx(0.005, abs=1e-5)
    finally:
        sys.setswitchinterval(before)


def test_a_cancelled_capture_leaves_no_thread_and_the_switch_interval_as_it_was(sample_takes):
    """track_views stopped by its progress callback midway: every decode and detection thread
    has ended and the interpreter's switch interval is back to what it was."""
    import sys
    import threading

    from lampcap.core.errors import CancelledError

    infos = {v: read_info(path) for v, path in zip(("front", "left", "right"), sample_takes)}
    calls = []

    def progress(view, frame, total):
        calls.append(frame)
        return len(calls) < 40

    before = sys.getswitchinterval()
    with pytest.raises(CancelledError):
        views.track_views(infos, Settings(), progress)
    assert len(calls) == 40
    assert [t.name for t in threading.enumerate() if t.name.startswith("lampcap")] == []
    assert sys.getswitchinterval() == before
