"""First-frame identification (paper 3.6): which candidate is which lamp, by colour and position.

The first frame of every take shows the subject standing. Each lamp has a hue (the palette) and a
place in a standing body: its height as a fraction of the body's height in the image and, in the
front view, its side (right-side lamps appear on the image's left). The candidates are assigned
to lamps all at once by a minimum-cost matching over hue distance and these position priors.
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np
from scipy.optimize import linear_sum_assignment

from ..detection.hue import hue_distance
from ..errors import LampsNotFoundError
from ..lamps import (EXPECTED_VISIBLE, LAMP_INDEX, LAMPS, SEGMENT_SHARE, SEGMENTS,
                     SHARED_WITH_FRONT)
from ..settings import Settings
from ..values import Detection
from .body import PARENTS


class StandingPrior(NamedTuple):
    """Where a lamp lies in a standing body: height range from the head (0) to the ankles (1)."""

    low: float
    high: float


#: Heights allow arms hanging down, held out in a T or raised a little.
STANDING: dict[str, StandingPrior] = {
    "head": StandingPrior(0.0, 0.05),
    "neck": StandingPrior(0.08, 0.18),
    "shoulder.R": StandingPrior(0.12, 0.24), "shoulder.L": StandingPrior(0.12, 0.24),
    "elbow.R": StandingPrior(0.05, 0.45), "elbow.L": StandingPrior(0.05, 0.45),
    "wrist.R": StandingPrior(0.0, 0.62), "wrist.L": StandingPrior(0.0, 0.62),
    "waist": StandingPrior(0.35, 0.52),
    "hip.R": StandingPrior(0.42, 0.60), "hip.L": StandingPrior(0.42, 0.60),
    "knee.R": StandingPrior(0.62, 0.82), "knee.L": StandingPrior(0.62, 0.82),
    "ankle.R": StandingPrior(0.88, 1.0), "ankle.L": StandingPrior(0.88, 1.0),
}

#: Cost weights: a hue error of HUE_SCALE degrees costs 1, and so does being HEIGHT_SCALE of the
#: body height outside a lamp's height range, or SIDE_SCALE on the wrong side of the centre line.
HUE_SCALE = 20.0
HEIGHT_SCALE = 0.05
SIDE_SCALE = 0.03
#: Extra cost of calling a candidate a far-side lamp in a side view: those are usually hidden, so
#: a near-side lamp of the same hue takes the candidate first.
FAR_SIDE_COST = 3.0
#: A pairing that costs more than this is no match: the lamp counts as not found.
MAX_COST = 9.0
#: Nor is a candidate more than this many degrees off a lamp's palette hue (LEDs, white balance
#: and compression moved the hard set's lamps up to about 25 from theirs; a side view's ankle lost
#: in its glow on the floor was called on a 56-degree-off sliver and tracked in that colour).
MAX_HUE_OFF = 40.0
#: Stray light: a candidate larger than this many times the median candidate's area is a window,
#: a screen or a reflection, not a lamp...
MAX_AREA_RATIO = 8.0
#: ...and so is one farther than this share of the frame height from every other candidate of
#: the body (the largest group of candidates linked by such steps). A standing body filling the
#: whole frame height has its longest segment (thigh, shin) at ~0.27 of it.
BODY_LINK_SHARE = 0.3
#: In a side take, the head or the waist is not identified on a candidate smaller than
#: SLIVER_SHARE of the frame's median candidate area unless its hue is FAR_HUE_MARGIN degrees
#: nearer the lamp's palette hue than any far-side lamp's. A lamp partly hidden still shows its
#: colour, but a sliver where it is hidden can be the far arm's light past the body, of a mixed
#: hue: a side view's hidden waist (palette 0) was identified on a 9-28 px scrap of the far
#: wrist (334-337 against its 315; the frame's lamps ~50 px) and its track followed that wrist
#: for 20 frames. It is identified where it shows (the opening's later frames), or re-acquired.
#: Not the neck: it often shows partly past the near shoulder, 20 off its palette hue, where no
#: margin tells it from the far lamps' on either side of its hue.
SLIVER_LAMPS = ("head", "waist")
SLIVER_SHARE = 0.6
FAR_HUE_MARGIN = 10.0
#: Measured hues closer than this (degrees) cannot be told apart by colour.
CONFUSABLE_HUE = 15.0
#: Lamps closer than this share of the head-to-ankles span in the first frame are "near".
NEAR_SHARE = 0.15


def _side_sign(name: str, view: str) -> int:
    """Expected sign of (x - centre) in the image: right-side lamps are on the image's left."""
    if view != "front":
        return 0
    return -1 if name.endswith(".R") else (1 if name.endswith(".L") else 0)


def assignment_cost(det: Detection, view: str, palette: dict[str, float]) -> np.ndarray:
    """Cost of calling candidate j lamp i, shape (15, n)."""
    xy = det.xy
    top, bottom = xy[:, 1].min(), xy[:, 1].max()
    span = max(bottom - top, 1.0)
    height = (xy[:, 1] - top) / span
    centre = np.median(xy[:, 0])
    across = (xy[:, 0] - centre) / span
    cost = np.empty((len(LAMPS), len(xy)))
    for i, name in enumerate(LAMPS):
        off = np.nan_to_num(hue_distance(det.hue, palette[name]), nan=180.0)
        hue_cost = np.where(off > MAX_HUE_OFF, np.inf, (off / HUE_SCALE) ** 2)
        prior = STANDING[name]
        outside = np.maximum(prior.low - height, 0) + np.maximum(height - prior.high, 0)
        side = _side_sign(name, view)
        wrong_side = np.maximum(-side * across, 0) if side else 0.0
        far = FAR_SIDE_COST if view != "front" and name not in SHARED_WITH_FRONT[view] else 0.0
        cost[i] = hue_cost + outside / HEIGHT_SCALE + wrong_side / SIDE_SCALE + far
    return cost


def body_candidates(det: Detection, frame_height: int | None = None) -> np.ndarray:
    """Indices of the candidates that can be lamps on the body (stray lights left out).

    Candidates more than MAX_AREA_RATIO times the median area are dropped (a window, a screen).
    With frame_height, so is every candidate outside the body: the largest group of candidates
    joined by steps of at most BODY_LINK_SHARE of the frame height (a light in a corner).
    """
    index = np.arange(len(det.xy))
    if index.size == 0:
        return index
    index = index[det.area <= MAX_AREA_RATIO * np.median(det.area)]
    if frame_height is None or index.size < 2:
        return index
    link = np.linalg.norm(det.xy[index, None] - det.xy[None, index], axis=-1) \
        <= BODY_LINK_SHARE * frame_height
    group = np.full(index.size, -1)
    for start in range(index.size):
        if group[start] >= 0:
            continue
        group[start], frontier = start, [start]
        while frontier:
            reached = np.flatnonzero(link[frontier].any(axis=0) & (group < 0))
            group[reached] = start
            frontier = list(reached)
    return index[group == np.bincount(group).argmax()]


def identify_lamps(det: Detection, view: str, settings: Settings,
                   frame_height: int | None = None) -> np.ndarray:
    """Index of the candidate that is each lamp in one frame (-1: not seen), shape (15,).

    All lamps are assigned at once by a minimum-cost matching over colour and where a lamp lies
    in a standing body (assignment_cost), stray lights left out first (body_candidates; give
    frame_height to drop those away from the body too). A pairing that breaks the skeleton (a
    head below the neck or the waist, a wrist beyond its arm's reach of its elbow, shoulder or
    the neck) is rejected and the next best taken (implausible_lamps); a candidate far from a
    lamp's hue is none of its (MAX_HUE_OFF). No lamp is required: see identify_first_frame.
    """
    chosen = np.full(len(LAMPS), -1)
    if len(det.xy) == 0:
        return chosen
    body = body_candidates(det, frame_height)
    sub = det.subset(body)
    cost = assignment_cost(sub, view, settings.palette)
    span = max(float(np.ptp(sub.xy[:, 1])) if len(sub.xy) else 0.0, 1.0)
    for _ in range(len(LAMPS)):
        # One "no lamp" row per candidate at MAX_COST: a candidate that fits no lamp well (a
        # scrap of light) stays unassigned instead of pushing the lamps off their own candidates.
        padded = np.vstack([np.minimum(cost, MAX_COST * 10),
                            np.full((cost.shape[1],) * 2, MAX_COST)])
        rows, cols = linear_sum_assignment(padded)
        local = np.full(len(LAMPS), -1)
        for i, j in zip(rows, cols):
            if i < len(LAMPS) and cost[i, j] <= MAX_COST:
                local[i] = j
        wrong = implausible_lamps(sub.xy, local, cost, span)
        if wrong < 0:
            break
        cost[wrong, local[wrong]] = np.inf  # that pairing is out: the next best is taken
    chosen[local >= 0] = body[local[local >= 0]]
    return chosen


def without_slivers(det: Detection, chosen: np.ndarray, view: str,
                    palette: dict[str, float]) -> np.ndarray:
    """chosen (15,: each lamp's candidate in det, -1 none) with each of a side take's
    SLIVER_LAMPS left unidentified where its candidate is a sliver whose hue may be a far-side
    lamp's (SLIVER_SHARE, FAR_HUE_MARGIN); a copy."""
    out = np.array(chosen, copy=True)
    if view == "front" or not len(det.area):
        return out
    far = np.array([palette[n] for n in LAMPS if n not in SHARED_WITH_FRONT[view]])
    for name in SLIVER_LAMPS:
        j = out[LAMP_INDEX[name]]
        if j < 0 or det.area[j] >= SLIVER_SHARE * np.median(det.area):
            continue
        own = hue_distance(det.hue[j], palette[name])
        if not own + FAR_HUE_MARGIN <= np.min(hue_distance(det.hue[j], far)):
            out[LAMP_INDEX[name]] = -1
    return out


#: Pairs (upper, lower) of lamps whose order in height any standing start keeps.
ABOVE: tuple[tuple[str, str], ...] = (
    ("head", "waist"), ("neck", "waist"), ("head", "knee.R"), ("head", "knee.L"),
    ("waist", "ankle.R"), ("waist", "ankle.L"), ("neck", "knee.R"), ("neck", "knee.L"))
#: ...and the pairs identification also holds to (the head above the neck; a knee above its
#: ankle: a side view's ankle lost in its own glow on the floor was called the far knee's light).
IDENTIFY_ABOVE = ABOVE + (("head", "neck"), ("knee.R", "ankle.R"), ("knee.L", "ankle.L"))
#: A lamp farther from a joint up its chain than this many times the chain's typical share of
#: the body's span (the sum of its segments' lamps.SEGMENT_SHARE) breaks the skeleton.
MAX_REACH_SHARE = 2.0


def _reach_pairs() -> tuple[tuple[int, int, float], ...]:
    """(joint, lamp, share): every lamp and each joint up its chain (body.PARENTS: the waist
    hangs from the neck), with the chain's typical share of the body's span between them (a
    wrist and its elbow, and its shoulder and the neck when the elbow is not identified)."""
    pairs = []
    for lamp in range(len(LAMPS)):
        node, share, passed = lamp, 0.0, {lamp}
        while True:
            node, segment = PARENTS[node]
            if node in passed:  # up the torso and back: the neck and the waist hang each other
                break
            passed.add(node)
            share += SEGMENT_SHARE[segment]
            pairs.append((node, lamp, share))
    return tuple(pairs)


REACH_PAIRS = _reach_pairs()


def implausible_lamps(xy: np.ndarray, chosen: np.ndarray, cost: np.ndarray, span: float) -> int:
    """The lamp whose pairing breaks the skeleton most surely (the costlier of two lamps in the
    wrong height order, IDENTIFY_ABOVE, or one beyond its reach of a joint up its chain,
    REACH_PAIRS), or -1 when none does.

    xy are the candidates' positions, chosen each lamp's candidate (-1: none), cost the
    assignment costs (15, n) and span the body's height in the image (px).
    """
    def pair_cost(i):
        return cost[i, chosen[i]]

    worst, worst_cost = -1, -np.inf
    for upper, lower in IDENTIFY_ABOVE:
        a, b = LAMP_INDEX[upper], LAMP_INDEX[lower]
        if chosen[a] >= 0 and chosen[b] >= 0 and xy[chosen[a], 1] >= xy[chosen[b], 1]:
            lamp = a if pair_cost(a) >= pair_cost(b) else b
            if pair_cost(lamp) > worst_cost:
                worst, worst_cost = lamp, pair_cost(lamp)
    for a, b, share in REACH_PAIRS:
        if chosen[a] < 0 or chosen[b] < 0:
            continue
        if np.linalg.norm(xy[chosen[a]] - xy[chosen[b]]) > MAX_REACH_SHARE * share * span:
            # On a tie the lamp farther out: the joint nearer the trunk is the surer.
            lamp = b if pair_cost(b) >= pair_cost(a) else a
            if pair_cost(lamp) > worst_cost:
                worst, worst_cost = lamp, pair_cost(lamp)
    return worst


def identify_first_frame(det: Detection, view: str, settings: Settings,
                         source: str = "", frame_height: int | None = None) -> np.ndarray:
    """Index of the candidate that is each lamp in the first frame (-1: not seen), shape (15,).

    identify_lamps, where every lamp in EXPECTED_VISIBLE[view] must be found; otherwise
    LampsNotFoundError names the missing ones. source names the take in messages.
    """
    label = source or view
    expected = EXPECTED_VISIBLE[view]
    if len(det.xy) == 0:
        raise LampsNotFoundError(
            f"{label}: found no lamps in frame 0; is the room dark and are the lamps lit?")
    chosen = identify_lamps(det, view, settings, frame_height)
    missing = [n for n in expected if chosen[LAMPS.index(n)] < 0]
    if missing:
        found = len(expected) - len(missing)
        raise LampsNotFoundError(
            f"{label}: found {found} of {len(expected)} lamps in frame 0; missing: "
            + ", ".join(missing)
            + " (check they are lit, in the frame, and that their colours match the palette)")
    return chosen


def calibrated_hues(det: Detection, chosen: np.ndarray, palette: dict[str, float]) -> np.ndarray:
    """Each lamp's hue as the footage shows it, (15,) degrees.

    The palette is where identification starts; the hue measured in the first frame is what the
    tracker then looks for (LEDs, white balance and compression shift colours). Lamps not seen
    in the first frame keep the palette's hue, and so do lamps identified on a sliver split out
    of a blob (a piece under SLIVER_SHARE of the frame's median candidate area): the tail
    of another lamp's hue, not a lamp's own light (jacks2_640's left view: shoulder.L, hidden,
    took a 23 px sliver of the wrist's blob at 282 degrees, and with that hue never took its
    own light at 250-260 again).
    """
    hues = np.array([palette[name] for name in LAMPS], dtype=float)
    seen = chosen >= 0
    if seen.any() and len(det.split):
        taken = chosen[seen]
        sliver = det.split[taken] & (det.area[taken] < SLIVER_SHARE * np.median(det.area))
        seen[np.flatnonzero(seen)[sliver]] = False
    measured = det.hue[chosen[seen]]
    hues[np.flatnonzero(seen)] = np.where(np.isfinite(measured), measured, hues[seen])
    return hues


def hue_warnings(hues: np.ndarray, det: Detection, chosen: np.ndarray,
                 palette: dict[str, float]) -> list[str]:
    """Warnings for pairs of lamps whose measured hues are too close to be told apart.

    hues: each lamp's hue as the take's opening shows it (colours.steady_hues); det: the
    detections of the frame identification started from. Only pairs where it matters: both
    seen in that frame, their measured hues within CONFUSABLE_HUE, and either meant to differ
    (their palette hues are farther apart: the footage merged them) or likely to meet (joined
    by a segment, or near each other in that frame).
    Same-colour lamps by design that stay apart, like the default palette's head and waist, are
    told apart by position and do not warn.
    """
    seen = np.flatnonzero(chosen >= 0)
    if seen.size < 2:
        return []
    xy = det.xy[chosen[seen]]
    span = max(float(np.ptp(xy[:, 1])), 1.0)
    joined = {frozenset((s.axis, s.child)) for s in SEGMENTS}
    warnings = []
    for a_pos, a in enumerate(seen):
        for b_pos in range(a_pos + 1, seen.size):
            b = seen[b_pos]
            gap = float(hue_distance(hues[a], hues[b]))
            if not gap < CONFUSABLE_HUE:
                continue
            names = (LAMPS[a], LAMPS[b])
            meant_apart = hue_distance(palette[names[0]], palette[names[1]]) >= CONFUSABLE_HUE
            near = np.linalg.norm(xy[a_pos] - xy[b_pos]) < NEAR_SHARE * span
            if meant_apart or near or frozenset(names) in joined:
                warnings.append(
                    f"lamps {names[0]} and {names[1]} measure {hues[a]:.0f} and {hues[b]:.0f} "
                    "degrees over the take's opening, too close to tell apart by colour; give "
                    "one of them another colour (or a palette file that says which is which)")
    return warnings
