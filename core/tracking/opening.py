"""Identify a take over its opening seconds, not only in its first frame.

People film whatever their first frame is: in a side view the near arm hides the waist or the
near shoulder, in the front view the chin hides the neck lamp, a take may start black or fade
in, or start mid-stride. So identification (paper 3.6) looks at every frame of the opening
(OPENING_SECONDS) and starts from the one that shows the most of the lamps its view should
see; lamps it does not show come in later by their colour and the skeleton (the tracker's
re-acquisition), and the frames before are tracked backwards from where each lamp is known.
A take is refused only when no frame of its opening shows the body's trunk.
"""
from __future__ import annotations

import dataclasses
import itertools
import os
from collections.abc import Iterator
from dataclasses import dataclass, field

import numpy as np

from ..detection.detect import detect, detect_stream, queued_frames, stream_scale
from ..detection.threshold import frame_threshold, sampled_threshold
from ..errors import LampsNotFoundError, PaletteError
from ..files.stream import prefetch
from ..files.video import iter_frames
from ..lamps import CENTRE, EXPECTED_VISIBLE, LAMP_INDEX, LAMPS, MEASURED, SPLIT, mirror_name
from ..settings import Settings
from ..values import Detection, VideoInfo
from .identify import identify_lamps, without_slivers
from .stacking import stacked
from .tracker import TrackedFrame, track_frames

#: How much of a take's start identification may look at, in seconds.
OPENING_SECONDS = 4.0
#: A frame with fewer candidates than this is dark (a black or fading-in start): skipped.
MIN_CANDIDATES = 3
#: Identification needs at least this many of the centre line's lamps (lamps.CENTRE: the
#: trunk) in one frame...
MIN_TRUNK = 2
#: ...and this share of the lamps its view expects to see.
MIN_EXPECTED_SHARE = 0.6
#: A side take whose best frame shows this many more of the other side's expected lamps than of
#: its own is the other side's take.
SWAP_MARGIN = 2
#: A side take that shows this many of the far side's 6 lamps in this share of its frames is a
#: front take (the sides' own takes, the sample's and the hard set's: in at most 25%).
FAR_SIDE_LAMPS, FAR_SIDE_SHARE = 5, 0.75
#: The lamps of each side, and the chains whose bend tells a side take's facing.
_SIDE = {"left": ".L", "right": ".R"}
_BENDS = (("hip", "knee", "ankle", -1.0), ("shoulder", "elbow", "wrist", 1.0))


@dataclass(frozen=True)
class Opening:
    """Where a take's identification starts.

    Attributes
    ----------
    frame:
        The frame identification starts from (0 when the first frame shows every lamp the view
        expects).
    chosen:
        Index of the candidate that is each lamp in that frame, (15,); -1: not identified there.
    threshold:
        The intensity threshold of the take (paper 3.3), from its first lit frame.
    detections:
        The candidates of the opening's frames, from frame 0 (dark frames have none).
    hints:
        Per opening frame, each lamp's candidate as that frame alone identifies it, kept only
        where a next or previous frame agrees (steady_hints), (15,) each; None where no frame
        was identified. The trackers take a hint for a lamp they have not found (Tracker.step).
    rest:
        The take's frames after the opening's: the opening's decoder, left where the opening
        ends, so that tracking goes on decoding from there (None: open the take again and skip
        the opening). Iterate over it once; close it if it will not be.
    """

    frame: int
    chosen: np.ndarray
    threshold: int
    detections: tuple[Detection, ...]
    hints: tuple = ()
    rest: Iterator[np.ndarray] | None = field(default=None, compare=False, repr=False)

    def close(self) -> None:
        """Release the decoder of the frames after the opening (rest), if it is still open."""
        if self.rest is not None:
            self.rest.close()


def opening_frames(fps: float) -> int:
    """How many frames of a take at this frame rate its opening holds."""
    return max(1, int(round(OPENING_SECONDS * fps)))


def no_candidates() -> Detection:
    """A frame's detection with no candidate in it."""
    return Detection(xy=np.zeros((0, 2)), area=np.zeros(0), hue=np.zeros(0),
                     split=np.zeros(0, bool))


def first_lit(frames, settings: Settings, limit: int) -> tuple[int, int, np.ndarray | None,
                                                                Detection | None]:
    """Skip a dark start: (index of the first frame that shows at least MIN_CANDIDATES lamp
    candidates at its own threshold, that threshold, the frame, its detection) within `limit`
    frames of the iterator; (frames read, 0, None, None) when none does."""
    index = -1
    for index, frame in enumerate(frames):
        threshold = frame_threshold(frame)
        det = detect(frame, settings, threshold)
        if len(det.xy) >= MIN_CANDIDATES:
            return index, threshold, frame, det
        if index + 1 >= limit:
            break
    return index + 1, 0, None, None


def frame_score(chosen: np.ndarray, view: str) -> tuple[int, int]:
    """How well one frame's identification starts a take: (trunk lamps found, expected lamps
    found)."""
    trunk = sum(chosen[LAMP_INDEX[n]] >= 0 for n in CENTRE)
    expected = sum(chosen[LAMP_INDEX[n]] >= 0 for n in EXPECTED_VISIBLE[view])
    return int(trunk), int(expected)


def good_enough(score: tuple[int, int], view: str) -> bool:
    """Whether a frame with this score may start a take's identification."""
    return score[0] >= MIN_TRUNK and score[1] >= MIN_EXPECTED_SHARE * len(EXPECTED_VISIBLE[view])


def best_frame(detections: list[Detection], first_lit_frame: int, view: str, settings: Settings,
               frame_height: int, per_frame: list | None = None
               ) -> tuple[int, np.ndarray | None, tuple[int, int], np.ndarray]:
    """The opening's frame to start identification from: the first that shows every lamp the
    view expects, else the one that shows the most of them (the earliest of equals; frame_score).
    A side take's head or waist on a sliver of another colour is not shown there
    (identify.without_slivers).

    Returns (frame or -1, each lamp's candidate there, its score, which lamps any frame showed).
    per_frame, if given, is filled with each frame's identification (None where none was made).
    """
    expected = EXPECTED_VISIBLE[view]
    best, best_score, best_chosen = -1, (-1, -1), None
    ever = np.zeros(len(LAMPS), bool)
    if per_frame is not None:
        per_frame[:] = [None] * len(detections)
    for k in range(first_lit_frame, len(detections)):
        det = detections[k]
        if len(det.xy) < MIN_CANDIDATES:
            continue
        chosen = without_slivers(det, identify_lamps(det, view, settings, frame_height), view,
                                 settings.palette)
        if per_frame is not None:
            per_frame[k] = chosen
        ever |= chosen >= 0
        score = frame_score(chosen, view)
        if score[1] == len(expected):
            return k, chosen, score, ever
        if score > best_score:
            best, best_score, best_chosen = k, score, chosen
    return best, best_chosen, best_score, ever


def steady_hints(per_frame: list, detections: list[Detection], tolerance: float) -> tuple:
    """Each frame's identification (per_frame, from best_frame) kept only for the lamps that
    the next or the previous frame identifies on a candidate within tolerance px of this one's:
    a lamp one frame alone calls so (a scrap of a hidden lamp's light) is no hint."""
    hints = []
    for k, chosen in enumerate(per_frame):
        if chosen is None:
            hints.append(None)
            continue
        xy = np.where((chosen >= 0)[:, None], detections[k].xy[np.maximum(chosen, 0)]
                      if len(detections[k].xy) else np.nan, np.nan)
        agree = np.zeros(len(LAMPS), bool)
        for other in (k - 1, k + 1):
            if 0 <= other < len(per_frame) and per_frame[other] is not None:
                near = per_frame[other]
                there = np.where((near >= 0)[:, None], detections[other].xy[np.maximum(near, 0)],
                                 np.nan)
                agree |= np.linalg.norm(there - xy, axis=1) <= tolerance
        hints.append(np.where(agree, chosen, -1))
    return tuple(hints)


def identify_opening(detections: list[Detection], first_lit_frame: int, view: str,
                     settings: Settings, source: str, frame_height: int,
                     per_frame: list | None = None) -> tuple[int, np.ndarray]:
    """The frame of the opening to start identification from, and each lamp's candidate there
    (best_frame). Raises LampsNotFoundError naming the lamps never seen in the opening when no
    frame shows the trunk and enough of the lamps (good_enough); and, for a side take that shows
    the other side's lamps better than its own, one that says the takes may be swapped."""
    expected = EXPECTED_VISIBLE[view]
    best, chosen, score, ever = best_frame(detections, first_lit_frame, view, settings,
                                           frame_height, per_frame)
    other = {"left": "right", "right": "left"}.get(view)
    # The other side's check only where it can show SWAP_MARGIN more lamps than this one did.
    if other is not None and score[1] + SWAP_MARGIN <= len(EXPECTED_VISIBLE[other]):
        _, _, other_score, _ = best_frame(detections, first_lit_frame, other, settings,
                                          frame_height)
        if other_score[1] - score[1] >= SWAP_MARGIN:
            raise LampsNotFoundError(
                f"{source} (given as the {view} take): it looks like the {other} take "
                f"(one frame shows {other_score[1]} of the {len(EXPECTED_VISIBLE[other])} lamps "
                f"a {other} take shows, none more than {max(score[1], 0)} of the "
                f"{len(expected)} a {view} take shows); if the left and right takes are "
                "swapped, swap them")
    if view == "front" and best >= 0 and shoulders_crossed(detections[best], chosen):
        check_palette_sides(detections, first_lit_frame, settings, source, frame_height,
                            (best, score))
    if best >= 0 and good_enough(score, view):
        return best, chosen
    if not ever.any():
        raise LampsNotFoundError(
            f"{source}: found no lamps in its first {len(detections)} frames; is the room dark "
            "and are the lamps lit?")
    never = [n for n in expected if not ever[LAMP_INDEX[n]]]
    where = f" (frame {best} shows the most: {score[1]} of {len(expected)})" if best >= 0 else ""
    missing = f"; never seen: {', '.join(never)}" if never else ""
    raise LampsNotFoundError(
        f"{source}: no frame of its first {len(detections)} frames shows enough of the body to "
        f"identify the lamps{where}{missing} (check they are lit, in the frame, and that their "
        "colours match the palette; start filming with the performer in view)")


def shoulders_crossed(det: Detection, chosen: np.ndarray) -> bool:
    """Whether the lamps identified as shoulder.L and shoulder.R in a front frame sit the wrong
    way round: shoulder.L on the image's left, where a performer facing the camera has the
    right shoulder."""
    left, right = chosen[LAMP_INDEX["shoulder.L"]], chosen[LAMP_INDEX["shoulder.R"]]
    return bool(left >= 0 and right >= 0 and det.xy[left, 0] < det.xy[right, 0])


def mirrored_palette(palette: dict[str, float]) -> dict[str, float]:
    """The palette with each .L lamp's hue and its .R partner's exchanged."""
    return {name: hue if mirror_name(name) is None else palette[mirror_name(name)]
            for name, hue in palette.items()}


def check_palette_sides(detections: list[Detection], first_lit_frame: int, settings: Settings,
                        source: str, frame_height: int, found: tuple[int, tuple[int, int]]):
    """Raise PaletteError if the front take's opening is identified at least as well, and sooner,
    with the palette's .L and .R hues exchanged (mirrored_palette) as with the palette as given,
    whose best frame and score are `found`: then the palette's sides are swapped (or the front
    take is mirrored, or filmed from behind). Called where the shoulders cross."""
    mirror = dataclasses.replace(settings, palette=mirrored_palette(settings.palette))
    frame, _, score, _ = best_frame(detections, first_lit_frame, "front", mirror, frame_height)
    if frame < 0 or score < found[1] or (score == found[1] and frame >= found[0]):
        return
    raise PaletteError(
        f"{source}: the lamps the palette calls .L sit on the image's left, a performer's right "
        "side: its .L and .R hues look swapped (exchanged, frame "
        f"{frame} shows {score[1]} of the {len(LAMPS)} lamps; as given, frame {found[0]} shows "
        f"{found[1][1]}); exchange them in the palette, not the takes (or un-mirror the front "
        "take, or film it facing the camera)")


def far_side_share(state: np.ndarray, view: str) -> float:
    """The share of a side take's frames that show FAR_SIDE_LAMPS or more of the lamps on the
    side its camera cannot see (a front take shows them all); state is (frames, 15)."""
    far = [LAMP_INDEX[n] for n in LAMPS if n.endswith(_SIDE["left" if view == "right"
                                                             else "right"])]
    seen = np.isin(state[:, far], (MEASURED, SPLIT)).sum(axis=1)
    return float(np.mean(seen >= FAR_SIDE_LAMPS)) if len(seen) else 0.0


def bend_evidence(xy: np.ndarray, state: np.ndarray, view: str) -> tuple[float, float]:
    """How a side take's near knee and elbow bend: (signed, total) sums, over the frames that
    show a chain's three lamps, of the sine of its bend. Signed so that a take filmed from
    `view` is positive (knees bend backwards, elbows forwards) and a mirrored one negative.
    xy (frames, 15, 2), state (frames, 15)."""
    side, signed, total = _SIDE[view], 0.0, 0.0
    for top, middle, end, sign in _BENDS:
        index = [LAMP_INDEX[n + side] for n in (top, middle, end)]
        shown = np.isin(state[:, index], (MEASURED, SPLIT)).all(axis=1)
        a, b, c = (xy[shown, i] for i in index)
        u, v = b - a, c - b
        sine = (u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0]) / np.maximum(np.linalg.norm(u, axis=1)
                                           * np.linalg.norm(v, axis=1), 1e-9)
        signed += sign * (1.0 if view == "left" else -1.0) * float(sine.sum())
        total += float(np.abs(sine).sum())
    return signed, total


def candidates_at(det: Detection, xy: np.ndarray, state: np.ndarray) -> np.ndarray:
    """Index of the candidate each lamp sits on (its measured or split position is a candidate's
    centroid), -1 where it sits on none, (15,)."""
    chosen = np.full(len(LAMPS), -1)
    on = np.isin(state, (MEASURED, SPLIT))
    if not len(det.xy):
        return chosen
    for i in np.flatnonzero(on):
        hit = np.flatnonzero((det.xy == xy[i]).all(axis=1))
        if hit.size:
            chosen[i] = hit[0]
    return chosen


def read_opening(info: VideoInfo, view: str, settings: Settings,
                 decoder_threads: int | None = None) -> Opening:
    """Decode and detect a take's opening and identify its lamps there (identify_opening).

    The threshold comes from the first lit frame (first_lit), unless the take fades in
    (steady_threshold): then from the frames past the fade, each fading frame detected at its
    own threshold (read_fade). Raises LampsNotFoundError (with the take's file name) when the
    opening shows too little. Decoding runs ahead in a thread of its own (files.stream), on a
    decoder of decoder_threads threads (None: OpenCV's default) that the Opening keeps, open
    after the opening's frames, for the rest of the take (Opening.rest).
    """
    name = os.path.basename(info.path)
    limit = opening_frames(info.fps)
    if settings.max_frames:
        limit = min(limit, settings.max_frames)
    take = iter_frames(info.path, settings.max_frames or None, decoder_threads)
    depth = queued_frames(info.height, info.width)
    frames = prefetch(lambda: itertools.islice(take, limit), depth)
    sampled: list[int] = []
    try:
        lit, threshold, frame, det = first_lit(frames, settings, limit)
        if det is None:
            raise LampsNotFoundError(
                f"{name}: found no lamps in its first {lit} frames; is the room dark and are "
                "the lamps lit?")
        detections = [no_candidates()] * lit + [det]
        detections += list(detect_stream(_sampling(frames, sampled), settings, threshold,
                                         stream_scale([det], info.height, info.width)))
        steady = steady_threshold(threshold, sampled)
        if steady != threshold:
            threshold, detections = steady, read_fade(info.path, limit, lit, steady, settings)
        per_frame: list = []
        start, chosen = identify_opening(detections, lit, view, settings, name, info.height,
                                         per_frame)
    except BaseException:
        frames.close()
        take.close()
        raise
    frames.close()   # read to its end: the decode thread has stopped after the opening
    tolerance = 0.5 * settings.search_window * settings.scale(info.height)
    return Opening(frame=start, chosen=chosen, threshold=threshold, detections=tuple(detections),
                   hints=steady_hints(per_frame, detections, tolerance), rest=take)


#: Every this many frames of the opening, a frame's own threshold is measured (steady_threshold).
THRESHOLD_STEP = 8
#: A take fades in when its opening's thresholds rise this many levels above the first lit
#: frame's...
FADE_LEVELS = 3
#: ...and by this factor: a take whose first lit frame is still fading in from black measured 5
#: against 18-19 once lit (the body's glow then joined lamps into blobs all take long).
FADE_RATIO = 1.25


def _sampling(frames, sampled: list[int]):
    """frames, passed on; every THRESHOLD_STEP-th frame's own threshold appended to sampled
    (threshold.sampled_threshold: on a subsample of a large frame)."""
    for k, frame in enumerate(frames):
        if k % THRESHOLD_STEP == THRESHOLD_STEP - 1:
            sampled.append(sampled_threshold(frame))
        yield frame


def steady_threshold(first: int, sampled: list[int]) -> int:
    """The take's threshold: the first lit frame's, or the median of the opening's sampled
    thresholds where those rise well above it (a fade-in: FADE_LEVELS and FADE_RATIO)."""
    if not sampled:
        return first
    steady = int(np.median(sampled))
    return steady if steady >= max(first + FADE_LEVELS, FADE_RATIO * first) else first


def read_fade(path: str, limit: int, lit: int, steady: int, settings: Settings) -> list[Detection]:
    """The opening's detections of a take that fades in: dark frames (before lit) none, each
    frame still fading (its own threshold below steady) at its own threshold, the rest at
    steady."""
    frames = iter_frames(path, limit)
    detections = []
    try:
        for k, frame in enumerate(frames):
            own = frame_threshold(frame) if k >= lit else 0
            if k >= lit and own >= steady:
                detections.append(detect(frame, settings, steady))
                detections += list(detect_stream(frames, settings, steady))
                break
            detections.append(detect(frame, settings, own) if k >= lit else no_candidates())
    finally:
        frames.close()
    return detections


def track_opening_backwards(rows: TrackedFrame, opening: Opening, fps: float, frame_height: int,
                            settings: Settings, hues: np.ndarray,
                            heights: np.ndarray | None = None,
                            rigid_trunk: bool = False) -> TrackedFrame:
    """The take's tracks from frame 0: `rows` (tracked forwards from opening.frame) with the
    frames before it, and every lamp's frames before it was first found, tracked backwards.

    Backwards from the opening's frame where the forward tracks hold the most lamps found:
    there, each lamp starts on the candidate the forward pass found it on. A lamp-frame takes
    the backward track where the forward one did not find the lamp (or does not reach).
    """
    start, detections = opening.frame, opening.detections
    reach = min(len(detections) - start, len(rows.state))
    found = np.isin(rows.state[:reach], (MEASURED, SPLIT))
    best = int(np.argmax(found.sum(axis=1)))
    last = start + best
    if last == 0:
        return rows
    chosen = candidates_at(detections[last], rows.xy[best], rows.state[best])
    hints = list(opening.hints[:last + 1])[::-1] if opening.hints else None
    back = stacked(track_frames(detections[last::-1], chosen, fps, frame_height, settings, hues,
                                hints, None if heights is None else heights[last::-1],
                                rigid_trunk))
    back = TrackedFrame(*(field[::-1] for field in back))  # frames 0..last
    later = TrackedFrame(*(field[best + 1:] for field in rows))
    overlap = TrackedFrame(*(field[:best + 1] for field in rows))
    take = ~np.isin(overlap.state, (MEASURED, SPLIT)) & np.isin(back.state[start:],
                                                                  (MEASURED, SPLIT))
    merged = [np.where(take.reshape(take.shape + (1,) * (f.ndim - 2)), b[start:], f)
              for f, b in zip(overlap, back)]
    fields = [np.concatenate([b[:start], m, lt]) for b, m, lt in zip(back, merged, later)]
    return TrackedFrame(*fields)


def identified_frames(rows: TrackedFrame, opening: Opening) -> np.ndarray:
    """The frame where each lamp was identified, (15,) int (-1: never): the opening's frame for
    the lamps it identified, else the first frame the tracker found the lamp in."""
    found = np.isin(rows.state, (MEASURED, SPLIT))
    first = np.where(found.any(axis=0), found.argmax(axis=0), -1)
    return np.where(opening.chosen >= 0, opening.frame, first)
