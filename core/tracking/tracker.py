"""Follow identified lamps from frame to frame (paper 3.8).

Per lamp: the motion vector v_n = p_n - p_(n-1); the next position predicted at constant velocity;
a square search window around the prediction (10x10 px at 320x240). When two or more candidates
fall inside a window, hue decides. Beyond the paper:

- All lamps are assigned at once, by a minimum-cost matching over distance to the prediction and
  hue error against each lamp's hue as CALIBRATED in the first frame, so two lamps never take
  the same candidate and identities hold where limbs cross (costs.py).
- The window grows with the lamp's speed and while it is unseen (settings.adaptive_window).
- A lamp its window misses (it was hidden, or never seen since the first frame) is found again
  by its colour and the skeleton: within its segment's reach of the nearest tracked joint up its
  chain (segment-length consistency), at a higher cost than any window match, and never on a
  candidate in another live lamp's window, so a tracked lamp keeps its own candidate first and
  a stray light, a window or another limb's lamp out of reach is never taken. Nor is a light
  the lamp has an alibi for: one that showed while the lamp was in view elsewhere
  (costs.inherited_alibis).
- Candidates far larger than a lamp (a window, a screen) are never taken.
- An unseen lamp's prediction stays within its segment's reach of its parent
  (body.within_reach), and it never takes the colour two nearby lamps make where their light
  overlaps (colours.blends).
- A blob between two adjacent colours inside both lamps' windows (one passing in front of the
  other) goes by where it lies, not by its hue (costs.match_costs).
- Every lamp-frame carries a confidence in [0, 1] (see :func:`match_confidence`).
- Given each lamp's expected image height per frame (a side take's, from the synchronised front
  take: heights.py), a candidate goes to the lamp whose colour and height it fits, and a lost
  lamp is found again where the front says it is (second_pass.py), one never found on any colour;
  the neck never far off the head-waist line.

Per frame the work is a few hundred numpy calls on (15, n) arrays, n the candidates (about 0.3
ms a frame, their call overhead most of it): no per-lamp loops; the candidates' offsets from the
predictions are measured once a frame (costs.window_offsets); re-acquisition and the blend test
only run on the candidates they can apply to, and the assignment solver only where a lamp or a
candidate has two allowed pairs.

A lamp with no candidate keeps moving along its prediction (state 'predicted', velocity fading);
after too long unseen it is 'missing' (no position). Short gaps that end with the lamp found again
are filled by linear interpolation ('interpolated', see gaps.fill_gaps).
"""
from __future__ import annotations

from collections.abc import Iterable, Iterator
from typing import NamedTuple

import numpy as np

from ..detection.hue import hue_distance
from ..lamps import CENTRE, LAMPS, MEASURED, MISSING, PREDICTED, SPLIT
from ..settings import Settings
from ..values import Detection
from .body import (body_shift, near_anchor, neck_off_spine, segment_lengths, segment_reach,
                   within_reach)
from .colours import adjacent_hues, follow_hue, hue_gates
from .skeleton import untangle
from .costs import (ALIBI_STEP, BIG, MAX_REACQUIRE_HOPS, REACQUIRE_COST, REACQUIRE_WINDOWS,
                    Expected, TakeConstants, height_costs, inherited_alibis,
                    match_costs, min_cost_matching, window_offsets)
from .heights import height_offsets

#: For the height test (costs.height_costs), another lamp claims a candidate whose hue is within
#: this many of its hue gates: a side view's light is often off its lamp's calibrated hue (an
#: elbow's seen through the shoulder's), so colour alone may not tell two neighbours apart.
COMPETITOR_GATES = 1.5
#: A lost lamp is found again by the front's height (Tracker._take_heights) on a candidate
#: within this many of its height tolerances.
REACQUIRE_HEIGHT = 0.5
#: ...and, where no lamp's colour fits a candidate at its height, on one in its window within
#: this many of its hue gates: its light merged with an arm lamp's passing in front of it (a
#: side view's neck behind the elbow) shows their mixed hue.
MERGED_HUE_GATES = 2.0
#: Never found by height alone (Tracker._take_unfound): a near arm passes at their height.
CENTRE_LINE = np.isin(LAMPS, CENTRE)
#: A lamp unseen for longer than this (seconds) is 'missing' rather than 'predicted'.
MAX_PREDICT_SECONDS = 0.5
#: Adaptive window: half-side grows by this much per pixel of the lamp's last motion vector...
SPEED_ALLOWANCE = 0.75
#: ...and by this fraction per frame while the lamp is unseen, up to WINDOW_GROWTH_CAP.
WINDOW_GROWTH = 0.5
WINDOW_GROWTH_CAP = 4.0
#: A window match of a lamp unseen for a while costs this times the log of how much its window
#: grew: its prediction is that much less sure (a Gaussian's normalisation), so a lamp seen last
#: frame keeps a same-colour candidate that an unseen lamp's grown window also covers.
UNSEEN_WEIGHT = 2.0
#: An unseen lamp's predicted velocity shrinks by this factor per frame.
VELOCITY_DAMPING = 0.8
#: The body's common motion is looked for within this many (paper) window half-sides.
BODY_SHIFT_REACH = 4.0
#: Candidates larger than this many times the median lamp area of the first frame are not lamps.
MAX_AREA_RATIO = 8.0
#: Confidence factors: a split centroid, a re-acquired lamp, a predicted one (per frame unseen,
#: starting from PREDICTED_CONFIDENCE); an interpolated one: gaps.INTERPOLATED_CONFIDENCE.
SPLIT_CONFIDENCE = 0.8
REACQUIRED_CONFIDENCE = 0.6
PREDICTED_CONFIDENCE = 0.5
_LAMPS = np.arange(len(LAMPS))
_NECK = LAMPS.index("neck")
_HELD_STATE, _NO_STATE = np.uint8(PREDICTED), np.uint8(MISSING)


class TrackedFrame(NamedTuple):
    """One frame of tracks: positions (15, 2) px (NaN: missing), states (15,), confidence (15,),
    the half-side (px) of each lamp's search window around its prediction (15,) and the area
    (px) of the candidate each lamp took (15,; NaN where it took none)."""

    xy: np.ndarray
    state: np.ndarray
    confidence: np.ndarray
    window: np.ndarray
    area: np.ndarray


class Match(NamedTuple):
    """One frame's matching: which lamps took a candidate (matched, (15,) bool; lamps, their
    indices), the candidate each of those took (taken), how (tier: 1 in its window, 2
    re-acquired) and at what cost, (k,) each."""

    matched: np.ndarray
    lamps: np.ndarray
    taken: np.ndarray
    tier: np.ndarray
    cost: np.ndarray


class Tracker:
    """The tracker of one take: what its first frame fixed (take), and each lamp's state so far.

    Built on the first frame (its tracks: first_frame); step then tracks each next frame, in
    order. Per lamp (15,): running (its hue, following the measurements), position (where it is
    or is predicted), last_seen (where it was last measured), velocity (px per frame), unseen
    (frames since it was last measured). untaken: the lights no lamp took the frame before, and
    untaken_alibis which lamps were elsewhere when they showed (costs.inherited_alibis).
    """

    def __init__(self, det: Detection, first: np.ndarray, fps: float, frame_height: int,
                 settings: Settings, hues: np.ndarray | None = None,
                 rigid_trunk: bool = False):
        """det: the first frame's candidates; first: the index of the candidate that is each
        lamp in it (-1: not seen; the lamp is then 'missing' until it is found by its colour near
        the skeleton). hues: the lamps' reference hues (default: measured in the first frame,
        the palette's for lamps not seen there). The window side is settings.search_window
        scaled to the frame height. rigid_trunk: see costs.TakeConstants (the front take's)."""
        n = len(LAMPS)
        #: Half-side (px) of a search window of settings.search_window at this frame height.
        self.half = 0.5 * settings.search_window * settings.scale(frame_height)
        #: Frames a lamp may stay unseen and 'predicted' before it is 'missing'.
        self.max_predict = max(1, int(round(MAX_PREDICT_SECONDS * fps)))
        self.adaptive_window = settings.adaptive_window
        xy, state, confidence = _first_frame(det, first)
        if hues is None:
            palette = np.array([settings.palette[name] for name in LAMPS])
            hues = np.where(first >= 0, det.hue[np.maximum(first, 0)], palette)
        reference = np.array(hues, dtype=float)     # a copy: _first_hues learns into it
        seen_area = det.area[first[first >= 0]] if len(det.area) else np.zeros(0)
        max_area = MAX_AREA_RATIO * float(np.median(seen_area)) if seen_area.size else np.inf
        self.take = TakeConstants(hues=reference, gates=hue_gates(reference),
                                  adjacent=adjacent_hues(reference), reach=segment_reach(xy),
                                  max_area=max_area, established=first >= 0,
                                  rigid_trunk=rigid_trunk)
        self.running = reference.copy()
        self.found = first >= 0
        self.position, self.last_seen, self.velocity = xy.copy(), xy.copy(), np.zeros((n, 2))
        self.unseen = np.where(first >= 0, 0, self.max_predict + 1)
        self.untaken, self.untaken_alibis = np.zeros((0, 2)), np.zeros((n, 0), bool)
        area = np.full(n, np.nan)
        area[first >= 0] = det.area[first[first >= 0]]
        self.first_frame = TrackedFrame(xy, state, confidence, np.full(n, self.half), area)

    def step(self, det: Detection, hint: np.ndarray | None = None,
             height: np.ndarray | None = None) -> TrackedFrame:
        """The tracks of the next frame, from its candidates: every lamp matched at once
        (costs.match_costs, costs.min_cost_matching), then moved on to this frame.

        hint: each lamp's candidate as this frame's own identification says (-1: none; see
        opening.steady_hints), taken by a lamp that is missing (_take_hints). height: each
        lamp's expected image height and tolerance (px) and whether it claims candidates by it,
        (15, 3) (NaN: none; a side take's,
        from the front: heights.height_prior): a candidate goes to the lamp whose colour and
        height it fits (costs.height_costs), and a lost lamp is found again there
        (_take_heights), also on a light of a mixed hue in its window where no lamp's colour
        fits that light at its height (MERGED_HUE_GATES)."""
        hue_error = hue_distance(det.hue, self.running[:, None])
        expected = self._expect(det, hue_error)
        alibis = inherited_alibis(det.xy, self.untaken, self.untaken_alibis,
                                  ALIBI_STEP * self.half)
        distance, in_window = window_offsets(det.xy, expected)
        cost, tier = match_costs(det, hue_error, expected, self.take, alibis, distance, in_window)
        if hint is not None:
            self._take_hints(det, hint, hue_error, expected, in_window, cost, tier)
        if height is not None and len(det.xy):
            gates = self.take.gates[:, None]
            colour = ~(hue_error > gates)
            z = height_offsets(det.xy[:, 1], height)
            height_costs(det, height, ~(hue_error > COMPETITOR_GATES * gates), cost, tier, z)
            self._take_heights(det, height, z, colour, cost, tier)
            merged = ~(hue_error > MERGED_HUE_GATES * gates) & in_window
            self._take_heights(det, height, z, merged, cost, tier, others=colour)
            self._take_unfound(det, height, z, expected, colour, cost, tier)
            off_spine = neck_off_spine(cost, det.xy, expected.predicted, BIG, self.take.reach)
        else:
            off_spine = None
        chosen = min_cost_matching(cost)
        self._untangle(det, chosen, hue_error, expected, cost, tier, off_spine)
        matched = chosen >= 0
        lamps = matched.nonzero()[0]
        taken = chosen[lamps]
        match = Match(matched, lamps, taken, tier[lamps, taken], cost[lamps, taken])
        self._leave_untaken(det, match, alibis, expected, distance)
        held = self._move(det, match, expected.predicted)
        split = det.split[taken]
        frame = self._tracked(det, match, held, expected.windows, split)
        if height is not None:
            self._first_hues(det, match, hue_error)
        self.found[match.lamps] = True
        self._follow_hues(det, match, split)
        return frame

    def _take_unfound(self, det: Detection, height: np.ndarray, z: np.ndarray,
                      expected: Expected, colour: np.ndarray, cost: np.ndarray,
                      tier: np.ndarray) -> None:
        """A lamp never found (palette hue only) may take a light of any colour at its height
        (_take_heights) in reach of its nearest known joint up its chain that no lamp's colour
        (colour (15, n): within its hue gate) fits there: a side shoulder read 40-70 deg off; it
        learns that hue (_first_hues)."""
        unfound = ~self.found & ~CENTRE_LINE
        if not unfound.any():
            return
        near = near_anchor(det.xy, expected.predicted, self.take.reach, MAX_REACQUIRE_HOPS)
        self._take_heights(det, height, z, unfound[:, None] & near & ~det.split[None, :], cost,
                           tier, others=colour)

    def _first_hues(self, det: Detection, match: Match, hue_error: np.ndarray) -> None:
        """A lamp first found on a whole light off its colour (_take_unfound) takes its hue."""
        lamps, taken = match.lamps, match.taken
        new = (~self.found[lamps] & ~det.split[taken] & np.isfinite(det.hue[taken])
               & (hue_error[lamps, taken] > self.take.gates[lamps]))
        lamps, taken = lamps[new], taken[new]
        if lamps.size:
            self.running[lamps] = self.take.hues[lamps] = det.hue[taken]
            self.take.gates[:] = hue_gates(self.take.hues)
            self.take.adjacent[:] = adjacent_hues(self.take.hues)

    def _untangle(self, det: Detection, chosen: np.ndarray, hue_error: np.ndarray,
                  expected: Expected, cost: np.ndarray, tier: np.ndarray,
                  off_spine: np.ndarray | None = None) -> None:
        """Trade back the candidates of two lamps of one colour that the skeleton says have
        traded lights (skeleton.untangle); each then counts as re-acquired. Only lamps matched
        in their windows count (a lamp just re-acquired may be on a wrong light). Changes
        chosen, cost and tier in place. The neck takes no candidate off_spine forbids (see
        body.neck_off_spine)."""
        if len(det.xy) < 2:
            return
        taken = np.maximum(chosen, 0)
        inside = (chosen >= 0) & (tier[_LAMPS, taken] == 1)
        if np.add.reduce(inside) < 2:
            return
        trusted = np.where(inside, chosen, -1)
        taken = np.maximum(trusted, 0)
        fits = hue_error[:, taken] <= self.take.gates[:, None]     # never a NaN hue's
        if off_spine is not None:
            fits[_NECK] &= ~off_spine[taken]
        for a, b in untangle(trusted, det.xy, fits & fits.T, self.take.reach):
            chosen[[a, b]] = chosen[[b, a]]
            for lamp in (a, b):
                cost[lamp, chosen[lamp]] = REACQUIRE_COST
                tier[lamp, chosen[lamp]] = 2

    def _take_hints(self, det: Detection, hint: np.ndarray, hue_error: np.ndarray,
                    expected: Expected, in_window: np.ndarray, cost: np.ndarray,
                    tier: np.ndarray) -> None:
        """A missing lamp (unseen longer than it may be predicted, or never found) may take the
        candidate this frame's own identification gives it (hint), as a re-acquisition, when
        that candidate is of its colour and in no window of a lamp seen the frame before (a
        shoulder hidden from the opening's best frame on, seen before it; in_window (15, n):
        costs.window_offsets'). Changes cost and tier in place."""
        lamps = np.flatnonzero((hint >= 0) & (self.unseen > self.max_predict))
        if not lamps.size or not len(det.xy):
            return
        taken = hint[lamps]
        error = hue_error[lamps, taken]
        ok = ~(error > self.take.gates[lamps]) & (det.area[taken] <= self.take.max_area)
        inside = in_window[:, taken] & ~expected.lost[:, None]
        ok &= ~inside.any(axis=0)
        lamps, taken = lamps[ok], taken[ok]
        cost[lamps, taken] = np.minimum(cost[lamps, taken], REACQUIRE_COST)
        tier[lamps, taken] = 2

    def _take_heights(self, det: Detection, height: np.ndarray, z: np.ndarray,
                      hue_ok: np.ndarray, cost: np.ndarray, tier: np.ndarray,
                      others: np.ndarray | None = None) -> None:
        """A lamp unseen the frame before, with no candidate allowed, may re-acquire a candidate
        that fits its colour and its expected height (height: see step; within REACQUIRE_HEIGHT)
        and no other lamp's both, when that candidate is no lamp's window match: the front says
        where it is (z (15, n): the candidates' height_offsets). others (15, n): where given,
        a candidate that any lamp's colour fits by others within one height tolerance (with a
        height: any lamp without one) is none of these, and hue_ok may be looser
        (MERGED_HUE_GATES). Changes cost and tier in place."""
        lamps = ((self.unseen > 0) & ~np.logical_or.reduce(tier > 0, axis=1)
                 & np.isfinite(height[:, 0]) & (height[:, 2] > 0)).nonzero()[0]
        if not lamps.size:
            return
        fits = (hue_ok & (z <= REACQUIRE_HEIGHT) & (height[:, 2, None] > 0)
                & (det.area <= self.take.max_area)[None, :])
        alone = np.add.reduce(fits, axis=0) == 1
        if others is not None:
            alone &= ~np.logical_or.reduce(others & ~(z > 1.0), axis=0)
        ok = fits[lamps] & (alone & ~np.logical_or.reduce(tier == 1, axis=0))[None, :]
        rows, cols = ok.nonzero()
        cost[lamps[rows], cols] = REACQUIRE_COST + np.square(z[lamps[rows], cols])
        tier[lamps[rows], cols] = 2

    def _expect(self, det: Detection, hue_error: np.ndarray) -> Expected:
        """Where each lamp is expected in this frame (at constant velocity, moved with the whole
        body, within its segment's reach), its window, and what its window match costs more."""
        unseen = self.unseen
        live = unseen <= self.max_predict
        predicted = np.where(live[:, None], self.position + self.velocity, np.nan)
        predicted += body_shift(det, predicted, hue_error, BODY_SHIFT_REACH * self.half)
        lost = unseen > 0
        if lost.any():
            predicted = within_reach(predicted, lost, self.take.reach)
        growth = np.minimum(1.0 + WINDOW_GROWTH * unseen, WINDOW_GROWTH_CAP)
        if self.adaptive_window:
            speed = np.sqrt(np.add.reduce(self.velocity * self.velocity, axis=1))
            windows = self.half * growth + SPEED_ALLOWANCE * speed
        else:
            windows = np.full(len(LAMPS), self.half)
        lengths = segment_lengths(np.where(lost[:, None], np.nan, self.position))
        return Expected(predicted=predicted, windows=windows, hues=self.running, lost=lost,
                        doubt=UNSEEN_WEIGHT * np.log(growth), lengths=lengths)

    def _leave_untaken(self, det: Detection, match: Match, alibis: np.ndarray,
                       expected: Expected, distance: np.ndarray) -> None:
        """Remember the lights no lamp took, and which lamps were elsewhere when they showed
        (distance (15, n): window_offsets')."""
        left = np.ones(len(det.xy), bool)
        left[match.taken] = False
        self.untaken = det.xy[left]
        if len(self.untaken):
            beyond = ~(distance[:, left] <= REACQUIRE_WINDOWS * expected.windows[:, None])
            self.untaken_alibis = alibis[:, left] | (beyond & ~expected.lost[:, None])
        else:
            self.untaken_alibis = np.zeros((len(LAMPS), 0), bool)

    def _move(self, det: Detection, match: Match, predicted: np.ndarray) -> np.ndarray:
        """Move each lamp on to this frame: a matched one to its candidate (its velocity from its
        last sighting), the others along their predictions while they may stay 'predicted'
        (their velocity fading). Returns which lamps are held on their predictions, (15,)."""
        unseen, lamps = self.unseen, match.lamps
        missed = ~match.matched
        unseen += missed
        held = missed & (unseen <= self.max_predict)
        self.position = np.where(held[:, None], predicted, self.position)
        self.velocity *= VELOCITY_DAMPING
        new, was, gap = det.xy[match.taken], self.last_seen[lamps], unseen[lamps]
        recent = (gap <= self.max_predict) & np.isfinite(was[:, 0])
        self.velocity[lamps] = np.where(recent[:, None], (new - was) / (gap + 1)[:, None], 0.0)
        self.position[lamps] = self.last_seen[lamps] = new
        unseen[lamps] = 0
        return held

    def _tracked(self, det: Detection, match: Match, held: np.ndarray,
                 windows: np.ndarray, split: np.ndarray) -> TrackedFrame:
        """This frame's tracks, once the lamps have moved on (_move); split: whether each
        candidate taken (match.taken) was split out of a merged blob."""
        lamps, taken = match.lamps, match.taken
        xy = np.where((held | match.matched)[:, None], self.position, np.nan)
        state = np.where(held, _HELD_STATE, _NO_STATE)
        state[lamps] = np.where(split, SPLIT, MEASURED)
        confidence = np.where(held, PREDICTED_CONFIDENCE * VELOCITY_DAMPING ** (self.unseen - 1),
                              0.0)
        confidence[lamps] = match_confidence(match.cost, match.tier, split)
        area = np.full(len(LAMPS), np.nan)
        area[lamps] = det.area[taken]
        return TrackedFrame(xy, state, confidence, windows, area)

    def _follow_hues(self, det: Detection, match: Match, split: np.ndarray) -> None:
        """Move the running hues of lamps matched in their windows (whole blobs with a hue;
        split: as _tracked's) toward the hues measured (colours.follow_hue)."""
        hue = det.hue[match.taken]
        follow = (match.tier == 1) & ~split & np.isfinite(hue)
        if follow.any():
            lamps = match.lamps[follow]
            self.running[lamps] = follow_hue(self.running[lamps], hue[follow],
                                             self.take.hues[lamps])


def track_frames(detections: Iterable[Detection], first: np.ndarray, fps: float,
                 frame_height: int, settings: Settings, hues: np.ndarray | None = None,
                 hints: list | None = None,
                 heights: np.ndarray | None = None,
                 rigid_trunk: bool = False) -> Iterator[TrackedFrame]:
    """Yield a TrackedFrame (xy, state, confidence, window, area) per frame, from the first frame
    on: a Tracker built on the first detection, then stepped through the others.

    detections yields each frame's candidates, the first frame's included; first, hues: see
    Tracker; hints: per frame from the first, each lamp's candidate by that frame's own
    identification or None (Tracker.step), for as many frames as it holds; heights: per frame
    from the first, each lamp's expected height, tolerance and claim, (frames, 15, 3)
    (Tracker.step), for as many frames as it holds; rigid_trunk: see Tracker.
    """
    iterator = iter(detections)
    det = next(iterator, None)
    if det is None:
        return
    hints = list(hints or ())
    tracker = Tracker(det, first, fps, frame_height, settings, hues, rigid_trunk)
    yield tracker.first_frame
    count = 0 if heights is None else len(heights)
    for k, det in enumerate(iterator, 1):
        yield tracker.step(det, hints[k] if k < len(hints) else None,
                           heights[k] if k < count else None)


def _first_frame(det: Detection, first: np.ndarray):
    """The first frame's positions, states and confidences: each lamp's candidate (first), or
    'missing'."""
    n = len(LAMPS)
    xy = np.full((n, 2), np.nan)
    state = np.full(n, MISSING, dtype=np.uint8)
    confidence = np.zeros(n)
    for i, j in enumerate(first):
        if j >= 0:
            xy[i] = det.xy[j]
            state[i] = SPLIT if det.split[j] else MEASURED
            confidence[i] = SPLIT_CONFIDENCE if det.split[j] else 1.0
    return xy, state, confidence


def match_confidence(cost: np.ndarray, tier: np.ndarray, split: np.ndarray) -> np.ndarray:
    """Confidence in [0, 1] of lamps matched to candidates at these costs (arrays alike).

    exp(-cost / 2): 1 for a candidate exactly at the prediction with the lamp's hue, ~0.6 at the
    window's edge; times SPLIT_CONFIDENCE for a centroid split out of a merged blob and
    REACQUIRED_CONFIDENCE for a lamp found again outside its window (tier 2; its cost less
    REACQUIRE_COST).
    """
    again = tier == 2
    value = np.exp(-0.5 * np.maximum(cost - REACQUIRE_COST * again, 0.0))
    return (value * np.where(split, SPLIT_CONFIDENCE, 1.0)
            * np.where(again, REACQUIRED_CONFIDENCE, 1.0))
