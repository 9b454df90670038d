"""Read takes from video files with OpenCV, one frame at a time, as a video player shows them.

Two things a player does that OpenCV's reader does not do by itself:

- **Display rotation.** A phone stores a portrait or upside-down take as the sensor's pixels plus
  a rotation in the file's metadata, and players turn the picture by it. OpenCV 4.11's FFmpeg
  backend reads that rotation (CAP_PROP_ORIENTATION_META, clockwise degrees) but turns frames
  only when asked (CAP_PROP_ORIENTATION_AUTO is off by default, and cannot be asked for when
  opening): lampcap asks after opening, and turns the frames itself (cv2.rotate) where a
  backend does not. Frames, width and height are the upright picture's.
- **Variable frame rate.** Phones record frames when the sensor delivers them, so the times
  between frames vary. Each frame's time is read from the file's packets (demuxed, not decoded:
  CAP_PROP_FORMAT -1, then CAP_PROP_POS_MSEC); where some frame is more than half a frame
  interval from its place on an even clock, the take is resampled to an even rate, its average
  (frames - 1 over the time from the first frame to the last), by showing at each even time the
  frame nearest it. The take's frame rate is then that average, and the capture warns.

A take whose frames are even and unrotated is read exactly as OpenCV reads it.
"""
from __future__ import annotations

import functools
import itertools
import os
from collections.abc import Iterator

# FFmpeg inside OpenCV prints its own complaints about broken files to stderr; lampcap reports
# them as one clear error instead. Read when the first video is opened.
os.environ.setdefault("OPENCV_FFMPEG_LOGLEVEL", "-8")

import cv2  # noqa: E402
import numpy as np

from ..errors import VideoError
from ..values import VideoInfo

#: cv2.rotate's code for each clockwise display rotation.
_TURNS = {90: cv2.ROTATE_90_CLOCKWISE, 180: cv2.ROTATE_180,
          270: cv2.ROTATE_90_COUNTERCLOCKWISE}


def _open(path: str, threads: int | None = None) -> tuple[cv2.VideoCapture, int | None]:
    """The take opened for reading, and the cv2.rotate code to turn each frame upright with
    (None: the frames come upright). threads: the decoder's threads (None: OpenCV's default)."""
    if not os.path.exists(path):
        raise VideoError(f"{path}: no such file; check the path of the take")
    if os.path.isdir(path):
        raise VideoError(f"{path}: is a folder, not a video file")
    if os.path.getsize(path) == 0:
        raise VideoError(f"{path}: the file is empty (an unfinished recording or copy?)")
    capture = None
    if threads is not None:
        capture = cv2.VideoCapture(path, cv2.CAP_FFMPEG, [cv2.CAP_PROP_N_THREADS, threads])
        if not capture.isOpened():  # not a file FFmpeg reads: OpenCV's other backends may
            capture.release()
            capture = None
    if capture is None:
        capture = cv2.VideoCapture(path)
    if not capture.isOpened():
        capture.release()
        raise VideoError(f"{path}: not a video OpenCV can read (try re-encoding it as H.264 .mp4)")
    return capture, _own_turn(capture)


def display_rotation(capture: cv2.VideoCapture) -> int:
    """The clockwise turn (0, 90, 180 or 270 degrees) the open file asks players to show its
    frames with; 0 where it says none or the backend cannot tell."""
    degrees = capture.get(cv2.CAP_PROP_ORIENTATION_META)
    if not np.isfinite(degrees):
        return 0
    degrees = int(round(degrees)) % 360
    return degrees if degrees in _TURNS else 0


def _own_turn(capture: cv2.VideoCapture) -> int | None:
    """The cv2.rotate code lampcap applies to the open file's frames: None where the file asks
    for no turn, or the backend turns its frames itself once asked (CAP_PROP_ORIENTATION_AUTO)."""
    degrees = display_rotation(capture)
    if degrees == 0 or backend_turns(capture):
        return None
    return _TURNS[degrees]


def backend_turns(capture: cv2.VideoCapture) -> bool:
    """Ask the open file's backend to turn frames by the display rotation itself; whether it
    does (OpenCV's FFmpeg backend does; width, height and frames are then upright)."""
    return bool(capture.set(cv2.CAP_PROP_ORIENTATION_AUTO, 1)
                and capture.get(cv2.CAP_PROP_ORIENTATION_AUTO) == 1)


def frame_times(path: str) -> np.ndarray | None:
    """Each frame's presentation time in ms, in display order (read-only), from the file's
    packets; None where the file's reader cannot give them (no FFmpeg, no timestamps).

    Reads the packets, not the pictures (no decoding), once per file version (by path, size
    and modification time) in a process.
    """
    try:
        stat = os.stat(path)
    except OSError:
        return None
    return _packet_times(os.path.abspath(path), stat.st_size, stat.st_mtime_ns)


#: Frames a decoder may show before frames it decodes earlier (H.264's and HEVC's most).
_REORDER = 16


@functools.lru_cache(maxsize=32)
def _packet_times(path: str, size: int, mtime_ns: int) -> np.ndarray | None:
    """frame_times of one version of a file (size and mtime_ns are the cache's key).

    Packets come in decoding order, which is not the display order. Where they end before the
    count the file announces (a damaged or cut-short file), the last frames shown may be among
    the packets never read, so the times of the last _REORDER frames read are not kept.
    """
    capture = cv2.VideoCapture(path, cv2.CAP_FFMPEG)
    try:
        if not capture.isOpened() or not capture.set(cv2.CAP_PROP_FORMAT, -1):
            return None
        announced = capture.get(cv2.CAP_PROP_FRAME_COUNT)
        times = []
        while capture.grab():
            times.append(capture.get(cv2.CAP_PROP_POS_MSEC))
    finally:
        capture.release()
    times = np.sort(np.array(times, dtype=float))
    if len(times) < announced:
        times = times[:len(times) - _REORDER]
    if len(times) < 2 or not np.isfinite(times).all() or times[-1] <= times[0]:
        return None
    times.setflags(write=False)
    return times


def even_frames(times: np.ndarray) -> np.ndarray | None:
    """The frames to show at len(times) even times from the first frame's time to the last's:
    at each, the index of the frame whose time is nearest (the earlier of two as near).

    None where that is every frame in order: no frame is more than half an interval from its
    even time, so the take is even as it is.
    """
    count = len(times)
    even = times[0] + (times[-1] - times[0]) * np.arange(count) / (count - 1)
    after = np.clip(np.searchsorted(times, even), 1, count - 1)
    before = after - 1
    nearest = np.where(even - times[before] <= times[after] - even, before, after)
    if np.array_equal(nearest, np.arange(count)):
        return None
    return nearest


def average_rate(times: np.ndarray) -> float:
    """Frames per second on average between the first frame and the last."""
    return float((len(times) - 1) * 1000.0 / (times[-1] - times[0]))


def read_info(path: str) -> VideoInfo:
    """Open a take and report its frame rate, size and frame count, as a player shows it.

    Raises VideoError for a missing file, a file that is not a readable video, or a take with no
    frames. The frame count is the container's; a reader that decodes fewer frames stops early.
    Width and height are the upright picture's (the file's display rotation applied). A take
    whose frame times are uneven (see the module's notes) reports its average rate, which its
    frames are resampled to (variable_rate).
    """
    capture, turn = _open(path)
    try:
        # The first frame decoded, not converted (a third of read's time at 1080p): its size is
        # the backend's, unless it does not say.
        if not capture.grab():
            raise VideoError(f"{path}: the video has no frames")
        width = int(capture.get(cv2.CAP_PROP_FRAME_WIDTH))
        height = int(capture.get(cv2.CAP_PROP_FRAME_HEIGHT))
        if width <= 0 or height <= 0:
            ok, frame = capture.retrieve()
            if not ok or frame is None:
                raise VideoError(f"{path}: the video has no frames")
            height, width = frame.shape[:2]
        fps = float(capture.get(cv2.CAP_PROP_FPS))
        count = int(capture.get(cv2.CAP_PROP_FRAME_COUNT))
        rotation = display_rotation(capture)
    finally:
        capture.release()
    if not np.isfinite(fps) or fps <= 0:
        raise VideoError(f"{path}: the video does not say its frame rate")
    if turn in (cv2.ROTATE_90_CLOCKWISE, cv2.ROTATE_90_COUNTERCLOCKWISE):
        width, height = height, width
    times = frame_times(path)
    variable = times is not None and even_frames(times) is not None
    if variable:
        fps = average_rate(times)
    return VideoInfo(path=path, fps=fps, width=width, height=height, frame_count=max(count, 1),
                     variable_rate=variable, rotation=rotation)


def iter_frames(path: str, max_frames: int | None = None,
                threads: int | None = None, start: int = 0) -> Iterator[np.ndarray]:
    """Yield the take's frames (BGR uint8, H x W x 3, upright) one by one; never holds the whole
    take.

    threads sets how many threads the decoder uses (None: OpenCV's default); start frames are
    skipped first (decoded, not converted: frame-exact where seeking is not), and max_frames
    counts from there. A take with uneven frame times yields its frames resampled to its
    average rate (even_frames): a frame shown twice comes as a copy.
    """
    capture, turn = _open(path, threads)
    try:
        times = frame_times(path)
        order = None if times is None else even_frames(times)
        if order is not None:
            yield from _resampled(capture, order, turn, start, max_frames)
            return
        for _ in range(start):
            if not capture.grab():
                return
        index = 0
        while max_frames is None or index < max_frames:
            ok, frame = capture.read()
            if not ok:
                break
            yield frame if turn is None else cv2.rotate(frame, turn)
            index += 1
    finally:
        capture.release()


def _resampled(capture: cv2.VideoCapture, order: np.ndarray, turn: int | None, start: int,
               max_frames: int | None) -> Iterator[np.ndarray]:
    """The open take's frames order[start:start + max_frames] (non-decreasing indices of
    decoded frames), then the frames after order[-1] in order; stops where decoding does."""
    stop = None if max_frames is None else start + max_frames
    index, frame = -1, None
    for slot in itertools.count(start) if stop is None else range(start, stop):
        wanted = _shown(order, slot)
        if wanted != index:
            while index < wanted - 1:  # dropped or skipped: decoded, not converted
                if not capture.grab():
                    return
                index += 1
            ok, frame = capture.read()
            if not ok:
                return
            index += 1
            if turn is not None:
                frame = cv2.rotate(frame, turn)
        # A frame shown again later goes out as a copy: what a consumer draws on one showing
        # is not on the next.
        again = (stop is None or slot + 1 < stop) and _shown(order, slot + 1) == wanted
        yield frame.copy() if again else frame


def _shown(order: np.ndarray, slot: int) -> int:
    """The decoded frame shown at a slot: order's, and past its end the frames that follow."""
    return int(order[slot]) if slot < len(order) else int(order[-1]) + slot - len(order) + 1


def reading_warnings(view: str, info: VideoInfo, frames: int,
                     max_frames: int | None = None) -> list[str]:
    """What the capture should say about reading a take: its frames resampled from a variable
    frame rate, and fewer frames decoded (`frames`) than the file announces (a damaged or
    cut-short recording; max_frames: the frames the capture asked for, None for all)."""
    name = os.path.basename(info.path)
    warnings = []
    if info.variable_rate:
        times = frame_times(info.path)
        order = even_frames(times) if times is not None else None
        unshown = 0 if order is None else len(times) - len(np.unique(order))
        warnings.append(
            f"{view}: {name} has a variable frame rate (as phones record): resampled to an even "
            f"{info.fps:.4g} frames/s, its average, showing at each even time the frame nearest "
            f"it ({unshown} of {len(order) if order is not None else frames} frames left out, "
            "as many shown twice)")
    wanted = info.frame_count if max_frames is None else min(info.frame_count, max_frames)
    if frames + 1 < wanted:  # one frame of slack: some containers estimate their count
        warnings.append(
            f"{view}: {name}: only {frames} of the {wanted} frames the file announces could be "
            "decoded (a damaged or cut-short recording?); the capture covers those "
            f"{frames / info.fps:.2f} s")
    return warnings


def rate_origin(info: VideoInfo) -> str:
    """Words to put after a take's frame rate in a message: where a variable-rate file's
    average came from; empty for an even take."""
    return " (the average of a variable-frame-rate file)" if info.variable_rate else ""
