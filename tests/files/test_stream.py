"""The decode thread yields the same frames in order and always stops cleanly."""
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from lampcap.core.errors import VideoError
from lampcap.core.files.stream import prefetch, prefetch_frames, quick_switches
from lampcap.core.files.video import iter_frames

SAMPLE = Path(__file__).resolve().parents[2] / "sample_blend" / "jumping_jacks" / "front.mp4"


def _decode_threads():
    return [t for t in threading.enumerate() if t.name == "lampcap-decode"]


def _wait_no_threads(timeout=5.0):
    end = time.monotonic() + timeout
    while _decode_threads() and time.monotonic() < end:
        time.sleep(0.01)
    return not _decode_threads()


@pytest.mark.parametrize("depth, threads", [(2, None), (4, 1)])
def test_same_frames_in_the_same_order_as_the_plain_reader(depth, threads):
    """Decoded ahead, and on one decoder thread, the frames are OpenCV's default reader's."""
    plain = list(iter_frames(str(SAMPLE), 40))
    ahead = list(prefetch_frames(str(SAMPLE), 40, depth=depth, threads=threads))
    assert len(ahead) == len(plain) == 40
    for a, b in zip(ahead, plain):
        np.testing.assert_array_equal(a, b)
    assert _wait_no_threads()


def test_leaving_early_stops_the_thread_and_closes_the_source():
    closed = threading.Event()

    def numbers():
        try:
            for i in range(10**9):
                yield i
        finally:
            closed.set()

    items = prefetch(numbers, depth=3)
    assert [next(items) for _ in range(5)] == [0, 1, 2, 3, 4]
    items.close()
    assert closed.wait(5.0)
    assert _wait_no_threads()


def test_cancelling_a_for_loop_midway_over_a_video():
    for index, _ in enumerate(prefetch_frames(str(SAMPLE), depth=1)):
        if index == 3:
            break
    assert _wait_no_threads()


def test_the_queue_is_bounded():
    made = []

    def counting():
        for i in range(100):
            made.append(i)
            yield i

    items = prefetch(counting, depth=2)
    next(items)
    time.sleep(0.3)
    assert len(made) <= 1 + 2 + 1      # the one taken, the queue, the one waiting to be put
    items.close()


def test_errors_reach_the_consumer():
    def failing():
        yield 1
        raise RuntimeError("decoder broke")

    items = prefetch(failing)
    assert next(items) == 1
    with pytest.raises(RuntimeError, match="decoder broke"):
        next(items)
    assert _wait_no_threads()


def test_a_missing_video_raises_the_readers_error():
    with pytest.raises(VideoError, match="no such file"):
        next(prefetch_frames("/nonexistent/take.mp4"))
    assert _wait_no_threads()


def test_depth_must_be_positive():
    with pytest.raises(ValueError, match="depth"):
        next(prefetch(lambda: iter([]), depth=0))


def test_quick_switches_sets_the_interval_and_the_last_block_restores_it():
    """Blocks open at once share the short interval; the one before comes back at the end,
    also when the block raises."""
    before = sys.getswitchinterval()
    try:
        sys.setswitchinterval(0.005)
        with quick_switches(0.001):
            assert sys.getswitchinterval() == pytest.approx(0.001)
            with pytest.raises(RuntimeError):
                with quick_switches(0.001):
                    raise RuntimeError("a take failed")
            assert sys.getswitchinterval() == pytest.approx(0.001)
        assert sys.getswitchinterval() == pytest.approx(0.005)
        sys.setswitchinterval(0.0002)      # never longer than the process had it
        with quick_switches(0.001):
            assert sys.getswitchinterval() == pytest.approx(0.0002, abs=1e-5)
    finally:
        sys.setswitchinterval(before)
