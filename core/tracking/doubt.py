"""Where a take's identities are in doubt: per lamp and frame, from what its tracks show.

A tracked lamp-frame is doubtful when

- "unseen": the lamp has been predicted or interpolated for more than UNSEEN_FRAMES frames:
  where it is is a guess (a predicted lamp that truly shows is off its lamp more often than not);
- "stretched": a segment it ends is longer than STRETCH times that segment's usual length in the
  take (a lamp on another lamp's light, out of its segment's reach; foreshortening only shortens);
- "crowded": another lamp lies within CROWDED_WINDOWS search-window half-sides of it: which of
  the two is which light is a toss-up.

Consecutive doubtful frames of a lamp, with gaps of at most MERGE_SECONDS between them, make a
stretch (doubtful_stretches), kept when it lasts MIN_SECONDS. report.json lists them all;
doubt_warning names the longest ones in one warning when they are worth a look (worth_warning:
one lasts WARN_SECONDS, or together they cover WARN_SHARE of the lamp-frames): a lamp hidden for
a few frames is doubtful for those frames and nothing more. Only the lamps a capture takes from
a view count (used_lamps).
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ..lamps import (AXES, CHILDREN, INTERPOLATED, LAMP_INDEX, LAMPS, MEASURED, MISSING, PREDICTED,
                     SEGMENT_SHARE, SHARED_WITH_FRONT, SPLIT)
from ..settings import Settings
from ..values import Track

#: Why a lamp-frame is doubtful, as its bit in doubt_flags.
REASONS: tuple[str, ...] = ("unseen", "stretched", "crowded")
UNSEEN, STRETCHED, CROWDED = (1 << k for k in range(len(REASONS)))
#: A lamp predicted or interpolated for more frames than this in a row is doubtful from then on.
UNSEEN_FRAMES = 2
#: A segment longer than this many times its usual length (its USUAL_PERCENTILE over the frames
#: that measure both its ends) is stretched...
STRETCH = 1.3
USUAL_PERCENTILE = 90
#: ...once that many frames measure it.
MIN_MEASURED = 5
#: Two lamps nearer each other than this many (unscaled) search-window half-sides are crowded.
CROWDED_WINDOWS = 0.5
#: Doubtful frames of a lamp this close (seconds) belong to one stretch...
MERGE_SECONDS = 0.2
#: ...and a stretch shorter than this (seconds; one frame at least) is left out: a lamp passing
#: another one is crowded for a frame or two and keeps its identity.
MIN_SECONDS = 0.1
#: How many stretches the warning names.
WARNED = 4
#: A capture is warned about its doubt when one stretch lasts this long (seconds)...
WARN_SECONDS = 0.5
#: ...or its stretches cover this share of the lamp-frames it takes from its views.
WARN_SHARE = 0.01


class Stretch(NamedTuple):
    """Frames first..last (inclusive, the take's own) of one view where a lamp is doubtful, and
    why (names of REASONS, in their order)."""

    view: str
    lamp: str
    first: int
    last: int
    reasons: tuple[str, ...]

    @property
    def frames(self) -> int:
        """How many frames the stretch spans."""
        return self.last - self.first + 1

    def as_dict(self) -> dict:
        """The stretch as report.json writes it (its view is the key it is listed under)."""
        return {"lamp": self.lamp, "first": self.first, "last": self.last,
                "reasons": list(self.reasons)}


def predicted_run(state: np.ndarray) -> np.ndarray:
    """For each lamp-frame, how many frames in a row up to it the lamp has been predicted or
    interpolated (0 where it is neither), (F, 15)."""
    held = (state == PREDICTED) | (state == INTERPOLATED)
    frame = np.arange(len(state))[:, None]
    last_other = np.maximum.accumulate(np.where(held, -1, frame), axis=0)  # -1: none yet
    return np.where(held, frame - last_other, 0)


def body_span(xy: np.ndarray, state: np.ndarray) -> float:
    """The take's usual head-to-ankles height (px): the median, over the frames that measure the
    head and an ankle, of the lower ankle's height below the head (NaN: none does)."""
    seen = np.isin(state, (MEASURED, SPLIT))
    y = np.where(seen, xy[..., 1], np.nan)
    ankles = np.fmax(y[:, LAMP_INDEX["ankle.R"]], y[:, LAMP_INDEX["ankle.L"]])
    span = ankles - y[:, LAMP_INDEX["head"]]
    span = span[np.isfinite(span)]
    return float(np.median(span)) if span.size else float("nan")


def stretched(xy: np.ndarray, state: np.ndarray) -> np.ndarray:
    """(F, 15) bool: the lamp ends a segment over STRETCH times its usual length there, the
    longer of its USUAL_PERCENTILE over the frames that measure both its ends and its typical
    share of the body's span (lamps.SEGMENT_SHARE; a side view may rarely show a segment at its
    full length). Of a segment with one end measured and the other not, only the other end."""
    seen = np.isin(state, (MEASURED, SPLIT))
    out = np.zeros(state.shape, bool)
    span = body_span(xy, state)
    for a, b, share in zip(AXES, CHILDREN, SEGMENT_SHARE):
        length = np.linalg.norm(xy[:, a] - xy[:, b], axis=1)
        both = seen[:, a] & seen[:, b]
        if both.sum() < MIN_MEASURED:
            continue
        usual = np.nanmax([np.percentile(length[both], USUAL_PERCENTILE), share * span])
        long = length > STRETCH * max(usual, 1e-9)
        # An end only guessed (predicted, interpolated) takes the blame from a measured one.
        out[:, a] |= long & ~(seen[:, a] & ~seen[:, b])
        out[:, b] |= long & ~(seen[:, b] & ~seen[:, a])
    return out


def crowded(xy: np.ndarray, near: float) -> np.ndarray:
    """(F, 15) bool: another lamp lies within `near` px of the lamp (NaN: nowhere)."""
    out = np.zeros(xy.shape[:2], bool)
    for a, b in zip(*np.triu_indices(len(LAMPS), 1)):   # pair by pair: a long take's (F,) each
        offset = xy[:, a] - xy[:, b]
        close = (offset * offset).sum(axis=1) < near * near
        out[:, a] |= close
        out[:, b] |= close
    return out


def doubt_flags(xy: np.ndarray, state: np.ndarray, half_window: float) -> np.ndarray:
    """(F, 15) uint8: each reported lamp-frame's doubts as bits (UNSEEN, STRETCHED, CROWDED),
    0 where there is none or the lamp is missing. xy (F, 15, 2) px, state (F, 15),
    half_window the take's search-window half-side (px, before it grows)."""
    reported = (state != MISSING) & np.isfinite(xy[..., 0])
    flags = np.where(predicted_run(state) > UNSEEN_FRAMES, UNSEEN, 0)
    flags |= np.where(stretched(xy, state), STRETCHED, 0)
    flags |= np.where(crowded(xy, CROWDED_WINDOWS * half_window), CROWDED, 0)
    return np.where(reported, flags, 0).astype(np.uint8)


def stretches_of(flags: np.ndarray, view: str, merge: int, shortest: int = 1) -> list[Stretch]:
    """The doubtful stretches of one take's doubt_flags: per lamp, runs of flagged frames with
    gaps of at most `merge` frames joined, those of at least `shortest` frames."""
    out = []
    for i, lamp in enumerate(LAMPS):
        frames = np.flatnonzero(flags[:, i])
        if not frames.size:
            continue
        breaks = np.flatnonzero(np.diff(frames) > merge + 1)
        for first, last in zip(np.r_[frames[0], frames[breaks + 1]],
                               np.r_[frames[breaks], frames[-1]]):
            if last - first + 1 < shortest:
                continue
            bits = np.bitwise_or.reduce(flags[first:last + 1, i])
            out.append(Stretch(view, lamp, int(first), int(last),
                               tuple(r for k, r in enumerate(REASONS) if bits & (1 << k))))
    return out


def used_lamps(view: str) -> np.ndarray:
    """(15,) bool: the lamps a capture takes from a take of this view: all of the front's; of a
    side take's, its own side's and the centre's (lamps.SHARED_WITH_FRONT), the far side's
    being hidden most of the time and used for nothing."""
    names = LAMPS if view == "front" else SHARED_WITH_FRONT[view]
    return np.isin(LAMPS, names)


def doubtful_stretches(track: Track, half_window: float) -> list[Stretch]:
    """The stretches of a take where a lamp the capture uses (used_lamps) is in doubt
    (doubt_flags, joined across gaps of MERGE_SECONDS, at least MIN_SECONDS long), lamp by lamp
    in the order of LAMPS. half_window: the take's search-window half-side (px)."""
    flags = doubt_flags(track.xy, track.state, half_window) * used_lamps(track.view)
    fps = track.info.fps
    return stretches_of(flags, track.view, int(round(MERGE_SECONDS * fps)),
                        max(1, int(round(MIN_SECONDS * fps))))


def doubtful_views(tracks: dict[str, Track], settings: Settings) -> dict[str, list[Stretch]]:
    """Each take's doubtful_stretches by view, its search window's half-side from the settings
    (settings.search_window, at the take's frame height)."""
    return {view: doubtful_stretches(track, 0.5 * settings.search_window
                                     * settings.scale(track.info.height))
            for view, track in tracks.items()}


def doubt_warning(stretches: list[Stretch], lamp_frames: int) -> str | None:
    """One warning naming the WARNED longest stretches ('left wrist.L frames 120-160'), with
    how many there are and the share of the capture's `lamp_frames` (those it takes from its
    views) they cover; None when there is none."""
    if not stretches:
        return None
    longest = sorted(stretches, key=lambda s: (s.first - s.last, s.view, s.first))[:WARNED]
    named = ", ".join(f"{s.view} {s.lamp} frames {s.first}-{s.last} ({'/'.join(s.reasons)})"
                      for s in longest)
    frames = sum(s.frames for s in stretches)
    more = f", and {len(stretches) - len(longest)} more" if len(stretches) > len(longest) else ""
    many = "stretch" if len(stretches) == 1 else "stretches"
    return (f"doubtful identity in {len(stretches)} {many} ({frames:,} of {lamp_frames:,} "
            f"lamp-frames, {100 * frames / max(lamp_frames, 1):.1f}%): {named}{more}; "
            "report.json's doubtful lists them all (check those frames, or film so the lamps "
            "stay apart and in view)")


def worth_warning(stretches: list[Stretch], lamp_frames: int, fps: dict[str, float]) -> bool:
    """Whether a capture's doubtful stretches are worth a warning: one lasts WARN_SECONDS (at
    its view's frame rate, fps: view -> frames/s), or together they cover WARN_SHARE of its
    `lamp_frames`."""
    if not stretches:
        return False
    lengths = [s.frames for s in stretches]
    return (any(n >= WARN_SECONDS * fps[s.view] for n, s in zip(lengths, stretches))
            or sum(lengths) >= WARN_SHARE * lamp_frames)


def used_lamp_frames(tracks: dict[str, Track]) -> int:
    """How many lamp-frames a capture takes from its takes: the used_lamps of each view that
    its track reports (not missing)."""
    return int(sum(np.count_nonzero((track.state != MISSING) & used_lamps(view))
                   for view, track in tracks.items()))


def doubt_report(tracks: dict[str, Track], settings: Settings) -> tuple[list[str], dict]:
    """A capture's doubt: its warnings (doubt_warning's one when worth_warning, or none) and
    report.json's ``doubtful`` (view -> the stretches as dicts), from doubtful_views."""
    doubtful = doubtful_views(tracks, settings)
    stretches = [s for found in doubtful.values() for s in found]
    lamp_frames = used_lamp_frames(tracks)
    fps = {view: track.info.fps for view, track in tracks.items()}
    warning = (doubt_warning(stretches, lamp_frames)
               if worth_warning(stretches, lamp_frames, fps) else None)
    return ([warning] if warning else []), {view: [s.as_dict() for s in found]
                                            for view, found in doubtful.items()}


def covered(stretches: list[dict], frames: int) -> np.ndarray:
    """(frames, 15) bool: the lamp-frames that one view's stretches, as report.json lists them
    (Stretch.as_dict), cover."""
    out = np.zeros((frames, len(LAMPS)), bool)
    for stretch in stretches:
        out[stretch["first"]:stretch["last"] + 1, LAMP_INDEX[stretch["lamp"]]] = True
    return out
