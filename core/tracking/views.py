"""Track a capture's takes, one per view: decode, detect, identify over the opening, track and
fill short gaps (track_take), several takes at once in threads of their own (track_views)."""
from __future__ import annotations

import contextlib
import dataclasses
import itertools
import os
import threading
from collections.abc import Callable, Iterable, Iterator
from concurrent.futures import Future, ThreadPoolExecutor, wait
from dataclasses import dataclass, field

import numpy as np

from ..detection.detect import detect_stream, queued_frames, stream_scale
from ..errors import CancelledError, LampsNotFoundError
from ..files.cache import cached_track, has_track
from ..files.stream import prefetch, prefetch_frames, quick_switches
from ..lamps import EXPECTED_VISIBLE, LAMP_INDEX, LAMPS
from ..settings import Settings
from ..values import Track, VideoInfo
from .colours import steady_hues
from .gaps import fill_gap_confidence, fill_gaps
from .identify import calibrated_hues, hue_warnings
from .mirror import MIRRORED, mirror_unseen
from .opening import Opening, identified_frames, read_opening, track_opening_backwards
from .side_opening import height_opening
from .stacking import stacked
from .tracker import track_frames

#: Called as progress(view, frame, frame_count); returning False cancels the capture. Calls come
#: from worker threads, one at a time; where takes are tracked at once (track_views), calls for
#: different views interleave.
Progress = Callable[[str, int, int], "bool | None"]
#: Gaps up to this long (seconds) between two sightings of a lamp are interpolated.
MAX_GAP_SECONDS = 0.25
#: The decoders that openings leave open for tracking (Opening.rest) are kept for frames of at
#: most this many pixels together (an idle decoder held 35 MB at 1080p, 60-80 MB at 4K), and
#: always for the takes tracked first (kept_decoders).
KEPT_DECODER_PIXELS = 3 * 1920 * 1080
#: Takes of frames of at most this many pixels are tracked with a 1 ms GIL switch interval
#: (stream.quick_switches): the three 1080p bench takes of 20 px lamps in 7.7-8.2 s against
#: 9.0-13.6 s at Python's 5 ms (medians, load 7-10), while 160 frames of a 4K take took 4.5-6.5
#: s against 3.8-5.3 s (three runs each way, alternated: a 4K frame takes four times as long
#: to decode as a 1080p one, so the wait weighs less, and the switches cost more).
QUICK_SWITCH_PIXELS = 1920 * 1080
#: Detections (a few kB a frame) that may wait for the tracker: it tracks the opening's frames
#: (OPENING_SECONDS) before it takes the first of them, and the rest of the take meanwhile is
#: decoded and detected.
DETECTED_AHEAD = 512


def track_take(info: VideoInfo, view: str, settings: Settings,
               progress: Progress | None = None,
               decoder_threads: int | None = None,
               opening: Opening | None = None,
               heights: np.ndarray | None = None,
               reading: Reading | None = None) -> tuple[Track, int]:
    """Detect, identify and track the lamps of one take; returns its Track and threshold.

    Identification looks at the take's opening (opening.read_opening, unless the opening is
    given): it starts from the opening's frame that shows the most lamps; the take is then
    tracked forwards from there, and backwards to frame 0 (opening.track_opening_backwards).
    decoder_threads: the video decoder's threads (None: OpenCV's default). heights: each
    lamp's expected image height, tolerance and claim per frame, (frames, 15, 3) (a side take's,
    from the front: heights.height_prior), or None. reading: where the take's detections are
    kept as they are read (an empty Reading), or read from instead of the video (a complete one:
    the take tracked again, not decoded again).
    """
    replay = reading is not None and reading.complete
    if replay:
        opening = reading.opening
    elif opening is None:
        opening = read_opening(info, view, settings, decoder_threads)
    if heights is not None:     # a side take tracked again: its opening checked by the front
        opening = height_opening(opening, heights, view,
                                 np.array([settings.palette[name] for name in LAMPS]))
    skip = len(opening.detections)
    # Decoded ahead in a thread, one of detection's batches at most (detect.queued_frames):
    # decoding the next batch overlaps detecting this one. The opening is detected already;
    # its decoder goes on from there (Opening.rest), else the take is opened again. A replay
    # (the take tracked again from its Reading) decodes nothing.
    depth = queued_frames(info.height, info.width)
    detected = None
    if replay:
        frames = None
    elif opening.rest is not None:
        frames = prefetch(lambda: opening.rest, depth)
    else:
        limit = None if settings.max_frames is None else max(settings.max_frames - skip, 0)
        frames = prefetch_frames(info.path, limit, depth, decoder_threads, start=skip)
    try:
        det0 = opening.detections[opening.frame]
        total = min(info.frame_count, settings.max_frames or info.frame_count)
        if replay:
            later = iter(reading.later)
        else:   # detected in batches of frames: one labelling of all their lamp regions at once
            scale = stream_scale(opening.detections, info.height, info.width)
            # In a thread of its own, DETECTED_AHEAD frames ahead at most: decoding and
            # detection go on while the tracker is busy with the opening's frames.
            later = detected = prefetch(
                lambda: detect_stream(frames, settings, opening.threshold, scale),
                DETECTED_AHEAD, name="lampcap-detect")
            if reading is not None:
                later = reading.record(opening, later)
        detections = itertools.chain(opening.detections[opening.frame:], later)
        hue = steady_hues(calibrated_hues(det0, opening.chosen, settings.palette),
                          opening.detections, opening.hints, opening.chosen,
                          np.array([settings.palette[n] for n in LAMPS]))
        tracked = track_frames(detections, opening.chosen, info.fps, info.height, settings, hue,
                               list(opening.hints[opening.frame:]),
                               None if heights is None else heights[opening.frame:],
                               rigid_trunk=view == "front")
        rows = stacked(_reported(tracked, view, total, progress, opening.frame))
    finally:
        if detected is not None:
            detected.close()    # stops the detection thread, which reads frames
        if frames is not None:
            frames.close()  # stops the decode thread and releases the video
    rows = track_opening_backwards(rows, opening, info.fps, info.height, settings, hue, heights,
                                   rigid_trunk=view == "front")
    max_gap = int(round(MAX_GAP_SECONDS * info.fps))
    confidence = fill_gap_confidence(rows.state, rows.confidence, max_gap)
    xy, state = fill_gaps(rows.xy, rows.state, max_gap)
    identified = identified_frames(rows, opening)
    never = [n for n in EXPECTED_VISIBLE[view] if identified[LAMP_INDEX[n]] < 0]
    mirrored: list[str] = []
    if never and view == "front":  # a hidden trunk side lamp: its partner's mirror image
        xy, state, confidence, mirrored = mirror_unseen(xy, state, confidence, never)
        never = [n for n in never if n not in mirrored]
    if never and view == "front":  # the front sets every joint: none can be left out
        raise LampsNotFoundError(
            f"{os.path.basename(info.path)}: found {len(LAMPS) - len(never)} of {len(LAMPS)} "
            f"lamps in the take; never seen: {', '.join(never)} (check they are lit, in the "
            "frame, and that their colours match the palette)")
    lost = [f"{os.path.basename(info.path)}: {', '.join(never)} never found (unlit, hidden "
            "all along, or far from its palette colour); its joints come from the other takes"
            ] if never else []
    lost += [f"{os.path.basename(info.path)}: {name} never found (hidden all along, or unlit); "
             f"placed as the mirror image of {MIRRORED[name][0]} about the body's centre line"
             for name in mirrored]
    warnings = tuple(f"{view}: {w}" for w in lost
                     + hue_warnings(hue, det0, opening.chosen, settings.palette))
    return Track(view=view, info=info, xy=xy, state=state, hue=hue, confidence=confidence,
                 window=rows.window, area=rows.area, warnings=warnings,
                 identified=identified), opening.threshold


@dataclass
class Reading:
    """A take's detections as its tracking read them, to track it again without decoding it:
    its opening, and the candidates of every frame after the opening (later). complete once
    every frame was read (track_take records into an empty Reading: record)."""

    opening: Opening | None = None
    later: list = field(default_factory=list)
    complete: bool = False

    def record(self, opening: Opening, detections: Iterable) -> Iterator:
        """detections, passed on, each kept in later; complete once they are all read."""
        self.opening, self.later, self.complete = opening, [], False
        for det in detections:
            self.later.append(det)
            yield det
        self.complete = True


def _reported(tracked: Iterable, view: str, total: int, progress: Progress | None,
              start: int = 0):
    """tracked's frames (from frame `start`), each reported to progress once tracked;
    CancelledError when progress returns False."""
    for index, frame in enumerate(tracked, start):
        if progress is not None and progress(view, index, total) is False:
            raise CancelledError("capture cancelled; nothing was changed")
        yield frame


def parallel_takes() -> int:
    """How many takes to track at once on this machine: one per two cores, at least one.

    A take keeps about two cores busy (its decode thread and its chain). On two cores, three
    takes at once measured no faster than one after the other (docs/BENCHMARKS.md) and held
    three decoders' frames (416 against 241 MB for 1-minute 1080p takes, measured with a 4-frame
    decode queue; a take now holds one detection batch in its decode queue and one in its
    detection thread: at 1080p two batches of 7 frames, about 90 MB).
    """
    return max(1, _cores() // 2)


def decoder_threads(takes: int) -> int:
    """Threads for each take's video decoder when `takes` takes are tracked at once: its share
    of the cores, at least one (OpenCV's default would give every decoder all of them).

    On 2 cores, one take at a time, two decoder threads tracked three 1080p takes in 6.38-6.46
    ms a frame against 6.47-6.88 ms on one thread, for 5% more CPU (interleaved, on a quiet
    machine).
    """
    return max(1, _cores() // max(1, takes))


def _cores() -> int:
    """Cores this process may run on."""
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    return cores or 1


def track_views(infos: dict[str, VideoInfo], settings: Settings,
                progress: Progress | None = None, cache_dir: str | None = None,
                workers: int | None = None, readings: dict[str, Reading] | None = None):
    """Track every take in `infos`, `workers` at a time (default parallel_takes()), each take in
    a thread of its own (with its decode thread): every take's opening first (read_opening),
    in view order, then the takes, the last view first.

    The takes are independent, and decoding, detection and much of tracking run in OpenCV and
    numpy calls that release the GIL, so with cores to spare, takes tracked together finish
    sooner. progress is called from the worker threads, one call at a time. When one take fails
    or progress returns False, the others stop at their next frame (or before they start); the
    error raised is the first take's (in view order) that is not a cancellation, else the
    cancellation.

    readings: view -> an empty Reading, to keep the detections of that take in as it is tracked
    (track_take; a take read from the cache is not decoded and keeps none).

    Returns (tracks, thresholds, cache_hits), each a dict by view; cache_hits is empty without
    a cache_dir.
    """
    pixels = max((info.width * info.height for info in infos.values()), default=0)
    # Decode threads wait less for the GIL (stream.quick_switches) where frames are small.
    with quick_switches() if pixels <= QUICK_SWITCH_PIXELS else contextlib.nullcontext():
        return _track_views(infos, settings, progress, cache_dir, workers, readings)


def _track_views(infos, settings, progress, cache_dir, workers, readings):
    stop = threading.Event()
    lock = threading.Lock()

    def view_progress(view: str, frame: int, total: int) -> bool:
        if stop.is_set():
            return False
        if progress is not None:
            with lock:
                if progress(view, frame, total) is False:
                    stop.set()
        return not stop.is_set()

    workers = min(len(infos), workers or parallel_takes())
    threads = decoder_threads(workers)
    # Every take's opening is identified before any take is tracked: a take that cannot be
    # identified fails in seconds, whatever the others' lengths. The takes are then tracked
    # last opening first, so the decoders tracking goes on with (Opening.rest) wait the least.
    todo = [view for view, info in infos.items()
            if cache_dir is None or not has_track(info, view, settings, cache_dir)]
    keep = kept_decoders([infos[view] for view in todo], workers)
    openings = {}
    try:
        for view, kept in zip(todo, keep):
            opening = read_opening(infos[view], view, settings, threads)
            if not kept:   # its tracking decodes the opening again
                opening.close()
                opening = dataclasses.replace(opening, rest=None)
            openings[view] = opening
    except BaseException:
        _close(openings)
        raise

    def one(view: str):
        def compute():
            return track_take(infos[view], view, settings, view_progress, threads,
                              openings.get(view), reading=(readings or {}).get(view))

        try:
            if stop.is_set():
                raise CancelledError("capture cancelled; nothing was changed")
            if cache_dir is None:
                return (*compute(), None)
            return cached_track(infos[view], view, settings, cache_dir, compute, view_progress)
        except BaseException:
            stop.set()
            raise

    pool = ThreadPoolExecutor(max_workers=workers, thread_name_prefix="lampcap-track")
    try:
        futures = {view: pool.submit(one, view) for view in reversed(infos)}
        futures = {view: futures[view] for view in infos}      # in view order
        wait(futures.values())
    except BaseException:  # Ctrl+C in this thread: the takes stop too, queued ones never start
        stop.set()
        raise
    finally:
        pool.shutdown()
        _close(openings)   # the decoders of takes never tracked (a failure, a cache hit)
    return _results(futures)


def kept_decoders(infos: list[VideoInfo], workers: int) -> list[bool]:
    """Whether each take's opening, read in this order and tracked in the reverse order,
    `workers` at a time, keeps its decoder for tracking to go on with: the takes tracked first
    do, the others while all kept decoders' frames add up to at most KEPT_DECODER_PIXELS."""
    pixels = [info.width * info.height for info in infos]
    first = max(0, len(infos) - workers)
    keep = [k >= first for k in range(len(infos))]
    total = sum(pixels[first:])
    for k in range(first):
        if total + pixels[k] <= KEPT_DECODER_PIXELS:
            keep[k], total = True, total + pixels[k]
    return keep


def _close(openings: dict[str, Opening]) -> None:
    for opening in openings.values():
        opening.close()


def _results(futures: dict[str, Future]) -> tuple[dict, dict, dict]:
    """(tracks, thresholds, cache_hits) by view from the takes' finished futures; raises the
    first take's error (in view order) that is not a cancellation, else the cancellation."""
    errors = [f.exception() for f in futures.values() if f.exception() is not None]
    if errors:
        raise next((e for e in errors if not isinstance(e, CancelledError)), errors[0])
    tracks, thresholds, cache_hits = {}, {}, {}
    for view, future in futures.items():
        tracks[view], thresholds[view], hit = future.result()
        if hit is not None:
            cache_hits[view] = hit
    return tracks, thresholds, cache_hits
