"""Decode ahead in a background thread, so decoding overlaps detection and tracking.

OpenCV's VideoCapture.read() and OpenCV's heavier calls release the GIL, so a decode thread and
the per-frame chain run on two cores at once. The queue between them is bounded: at most `depth`
decoded frames wait at any time, so memory stays flat whatever the take's length. The tracker's
many small numpy calls do hold the GIL; while takes are decoded, quick_switches shortens the
interpreter's switch interval so the decode thread is not kept waiting for it.
"""
from __future__ import annotations

import contextlib
import queue
import sys
import threading
from collections.abc import Callable, Iterator
from typing import TypeVar

import numpy as np

from .video import iter_frames

T = TypeVar("T")

#: Decoded frames that may wait for the consumer (each 1080p frame is 6 MB).
DEFAULT_DEPTH = 4
#: The interpreter's thread switch interval (seconds) while takes are decoded (quick_switches).
SWITCH_INTERVAL = 0.001
_END = object()
_switching = {"users": 0, "before": None}
_switch_lock = threading.Lock()


class _Failure:
    """An exception raised in the producer thread, carried to the consumer."""

    def __init__(self, error: BaseException):
        self.error = error


def prefetch(make: Callable[[], Iterator[T]], depth: int = DEFAULT_DEPTH,
             name: str = "lampcap-decode") -> Iterator[T]:
    """Iterate over make() in a background thread, at most `depth` items ahead.

    Parameters
    ----------
    make:
        Called once, in the background thread, to create the iterator (so a video is opened and
        read by the same thread).
    depth:
        Size of the queue between the threads (>= 1).
    name:
        The thread's name.

    Yields
    ------
    The items of make(), in order. An exception raised by make() or its iterator is raised here,
    in the consumer, at the point where the item would have come. Closing this generator (or
    dropping it, or leaving a for loop early) stops the thread and closes the producer's
    iterator (a video is released); it never leaves a thread behind.
    """
    if depth < 1:
        raise ValueError(f"depth must be at least 1, got {depth}")
    items: queue.Queue = queue.Queue(maxsize=depth)
    stop = threading.Event()

    def put(item) -> bool:
        while not stop.is_set():
            try:
                items.put(item, timeout=0.05)
                return True
            except queue.Full:
                continue
        return False

    def produce() -> None:
        source = None
        try:
            source = make()
            for item in source:
                if not put(item):
                    break
            else:
                put(_END)
        except BaseException as error:  # carried to the consumer, never lost in this thread
            put(_Failure(error))
        finally:
            close = getattr(source, "close", None)
            if close is not None:
                close()

    thread = threading.Thread(target=produce, name=name, daemon=True)
    thread.start()
    try:
        while True:
            item = items.get()
            if item is _END:
                return
            if isinstance(item, _Failure):
                raise item.error
            yield item
    finally:
        stop.set()
        while True:  # unblock a producer waiting on a full queue
            try:
                items.get_nowait()
            except queue.Empty:
                break
        thread.join()


def prefetch_frames(path: str, max_frames: int | None = None, depth: int = DEFAULT_DEPTH,
                    threads: int | None = None, start: int = 0) -> Iterator[np.ndarray]:
    """video.iter_frames(path, max_frames, threads, start), decoded ahead in a background
    thread (see prefetch)."""
    return prefetch(lambda: iter_frames(path, max_frames, threads, start), depth)


@contextlib.contextmanager
def quick_switches(interval: float | None = None):
    """Within this block, a thread waiting for the GIL waits at most `interval` seconds
    (default SWITCH_INTERVAL; sys.setswitchinterval, Python's default 5 ms, never raised), as
    long as one block is open in the process; the interval before is restored when the last
    one ends.

    A decode thread needs the GIL for a moment after each frame (VideoCapture.read returns it
    and it is queued) while the chain (detection, tracking) holds it in numpy calls on small
    arrays, which do not release it: at 5 ms, the decode thread would wait up to 5 ms a frame,
    longer than a 1080p frame takes to decode (3.6 ms on 2 cores), its decoder idle meanwhile.
    """
    interval = SWITCH_INTERVAL if interval is None else interval
    with _switch_lock:
        if _switching["users"] == 0:
            _switching["before"] = sys.getswitchinterval()
            sys.setswitchinterval(min(interval, _switching["before"]))
        _switching["users"] += 1
    try:
        yield
    finally:
        with _switch_lock:
            _switching["users"] -= 1
            if _switching["users"] == 0:
                sys.setswitchinterval(_switching["before"])
