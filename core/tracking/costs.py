"""What each lamp taking each candidate costs in a frame, and the matching that takes the least.

A window match (tier 1) costs the candidate's distance from the lamp's prediction, its hue error
and its segment-length consistency; a re-acquisition (tier 2: outside the lamp's window, by its
colour and the skeleton) costs more than any window match. min_cost_matching assigns all lamps
at once. The inputs are grouped: what the take's first frame fixed (TakeConstants), what the
tracker expects of each lamp this frame (Expected) and each lamp-candidate pair's measures
(Pairs).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import linear_sum_assignment

from ..lamps import LAMPS
from ..values import Detection
from .body import anchors, length_cost, near_neighbours, offsets
from .colours import between, blends
from .heights import height_offsets

#: Hue error (degrees) that costs as much as a candidate at the window's edge.
HUE_COST_SCALE = 30.0
#: Cost of a re-acquisition (outside the lamp's window, by colour and skeleton): more than any
#: window match, so a lamp tracked in its window keeps its candidate.
REACQUIRE_COST = 2.5
#: Extra cost per segment between a re-acquired lamp and the known joint it is found near: a
#: shoulder next to the neck before an ankle whose whole leg is unseen.
HOP_COST = 1.0
#: ...and it is looked for at most this many segments from a known joint: a side view's far
#: wrist, whose elbow and shoulder are hidden too, near the neck (at 2, such a wrist stayed
#: missing until its elbow or shoulder showed: docs/TRACKING.md).
MAX_REACQUIRE_HOPS = 3
#: A lamp not identified in frame 0 has only its palette's hue, never calibrated: it starts
#: from a candidate within this share of its hue gate. Compression shifts a small lamp's hue
#: (a 90-degree lamp's far-side light measured 69-84 degrees at H.264 crf 34, 20 of a 27-degree
#: gate); at half the gate such lamps stayed missing (docs/TRACKING.md).
NEW_LAMP_HUE_SHARE = 0.75
#: A tracked lamp keeps a candidate only it claims up to this many of its hue gates off its
#: hue (_held_by_position).
HELD_GATE_FACTOR = 2.0
#: A lamp lost only for a moment is re-acquired within this many of its windows.
REACQUIRE_WINDOWS = 3.0
#: A candidate left untaken within this share of a window half-side of one left untaken the
#: frame before is the same light, and keeps its alibis (see reacquire_costs).
ALIBI_STEP = 0.5
#: A candidate this many tolerances off a lamp's expected height (height_costs) is not taken...
HEIGHT_GATE = 1.0
#: ...and one within costs this much more per (offset / tolerance)^2.
HEIGHT_WEIGHT = 0.25
#: A far-side lamp (one that claims no candidate by its height: heights.height_prior) takes no
#: candidate beyond this many of its tolerances, whether or not another lamp fits it: its
#: height is less sure (farther from the side camera, its own offset seldom measured), but one
#: hidden behind the body, with no near lamp of its colour about, took near lights well off it.
FAR_HEIGHT_GATE = 3.0
#: The cost of a pair that is never allowed: min_cost_matching never takes a pair at BIG.
BIG = 1e6


@dataclass(frozen=True)
class TakeConstants:
    """What the tracker knows of a take from its first frame, fixed while it runs (per lamp), but
    for the hues, gates and adjacent colours, relearned when a lamp is first found off its colour
    (Tracker._first_hues)."""

    hues: np.ndarray          # (15,) reference hues (degrees), calibrated in the first frame
    gates: np.ndarray         # (15,) largest hue error each lamp accepts (colours.hue_gates)
    adjacent: np.ndarray      # (15, 15) bool: lamps of adjacent colours (colours.adjacent_hues)
    reach: np.ndarray         # (14,) px: each segment's reach (body.segment_reach)
    max_area: float           # px: candidates larger than this are not lamps
    established: np.ndarray   # (15,) bool: identified in the first frame
    rigid_trunk: bool = False # trunk lamps re-acquired near their seen neighbours (front)


@dataclass(frozen=True)
class Expected:
    """What the tracker expects of each lamp in this frame."""

    predicted: np.ndarray     # (15, 2) px: predicted position (NaN: no prediction)
    windows: np.ndarray       # (15,) px: half-side of the search window around it
    hues: np.ndarray          # (15,) degrees: running hue
    lost: np.ndarray          # (15,) bool: unseen the frame before
    doubt: np.ndarray         # (15,): what a window match costs an unseen lamp more
    lengths: np.ndarray       # (14,) px: last frame's segment lengths (NaN: not known)


@dataclass(frozen=True)
class Pairs:
    """Candidates and their measures against each lamp, for the candidates of one frame or some
    of them (of)."""

    xy: np.ndarray            # (n, 2) px
    split: np.ndarray         # (n,) bool: split out of a merged blob
    hue_error: np.ndarray     # (15, n) degrees from each lamp's hue (NaN hue: the lamp's gate)
    colour_ok: np.ndarray     # (15, n) bool: within the lamp's gate, and lamp-sized
    hue_term: np.ndarray      # (15, n): the hue error's cost
    distance: np.ndarray      # (15, n) px from each lamp's prediction (NaN: no prediction)
    alibis: np.ndarray        # (15, n) bool: see inherited_alibis

    def of(self, index: np.ndarray) -> Pairs:
        """These pairs for the candidates index only."""
        return Pairs(self.xy[index], self.split[index], self.hue_error[:, index],
                     self.colour_ok[:, index], self.hue_term[:, index],
                     self.distance[:, index], self.alibis[:, index])


def window_offsets(xy: np.ndarray, expected: Expected) -> tuple[np.ndarray, np.ndarray]:
    """The distance (px) of each candidate at xy (n, 2) from each lamp's prediction (NaN: none)
    and whether it lies in that lamp's search window, (15, n) each."""
    dx, dy, distance = offsets(xy, expected.predicted)
    # NaN offsets (no prediction) are in no window.
    return distance, np.maximum(np.abs(dx), np.abs(dy)) <= expected.windows[:, None]


def match_costs(det: Detection, hue_error: np.ndarray, expected: Expected, take: TakeConstants,
                alibis: np.ndarray, distance: np.ndarray,
                in_window: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Cost of lamp i taking candidate j, (15, n), and how it may take it (0 never, 1 in its
    window, 2 re-acquired by colour and skeleton). hue_error (15, n) is each candidate's hue
    distance (degrees) from each lamp's running hue, expected.hues (NaN for a candidate without
    hue); alibis (15, n): see inherited_alibis; distance, in_window (15, n): window_offsets'.

    Every match needs the lamp's hue within its gate and a lamp-sized candidate. A window match
    costs (distance / window)^2 + (hue error / HUE_COST_SCALE)^2 + the segment-length term
    (expected.lengths: last frame's, see body.length_cost) + expected.doubt (what an unseen lamp
    pays for its grown window). A lamp unseen the frame before (expected.lost) never takes a
    blend of two nearby lamps' light (colours.blends). A candidate inside the windows of two
    lamps seen the frame before whose colours are adjacent, of a hue between theirs and not
    split out of a larger blob, may be either lamp's light over the other's (a wrist passing in
    front of the neck, its colour smeared toward the neck's): each may take it, its hue error
    counting at most its gate, so where the candidate lies decides (shared_hue_error).
    Re-acquisition: see reacquire_costs.
    """
    n = len(LAMPS)
    if len(det.xy) == 0:
        return np.full((n, 0), BIG), np.zeros((n, 0), np.int8)
    live_in = in_window & ~expected.lost[:, None]     # in windows of lamps seen the frame before
    seen = np.add.reduce(live_in, axis=0)
    gated = shared_hue_error(det, hue_error, expected, take, live_in, seen)
    small = det.area <= take.max_area
    colour_ok = (gated <= take.gates[:, None]) & small
    hue_term = (gated / HUE_COST_SCALE) ** 2
    held = _held_by_position(det, gated, colour_ok, take, in_window, live_in, seen, small)
    tier1 = (colour_ok | held) & in_window
    cost = _window_costs(det.xy, tier1, distance, hue_term, expected)
    tier = tier1.astype(np.int8)
    # No candidate is re-acquired inside the window of a lamp seen the frame before, whatever
    # its colour: merged with that lamp, its hue no longer says whose it is. Only the others are
    # looked at for re-acquisition.
    free = (seen == 0).nonzero()[0]
    if free.size:
        pairs = Pairs(det.xy, det.split, gated, colour_ok, hue_term, distance, alibis)
        again, again_cost = reacquire_costs(pairs.of(free), expected, take)
        again &= ~tier1[:, free]
        cost[:, free] = np.where(again, again_cost, cost[:, free])
        tier[:, free] += 2 * again.astype(np.int8)
    _block_blends(cost, tier, hue_error, expected, in_window)
    return cost, tier


def _held_by_position(det: Detection, gated: np.ndarray, colour_ok: np.ndarray,
                      take: TakeConstants, in_window: np.ndarray, live_in: np.ndarray,
                      seen: np.ndarray, small: np.ndarray) -> np.ndarray:
    """(15, n) bool: window matches allowed by position beyond the hue gate. A lamp seen the
    frame before keeps a whole candidate inside its window, in no other such lamp's window and
    of no other predicted lamp's colour inside its window, up to HELD_GATE_FACTOR of its hue
    gate off its hue: a small moving lamp's hue scatters (motion blur, chroma subsampling: 20
    degrees off its usual hue in one frame on the hard set's walk, beyond a 15-degree gate),
    and no other lamp claims where it lies. live_in (15, n): in_window for lamps seen the frame
    before; small (n,): lamp-sized candidates."""
    alone = (seen == 1) & ~det.split & small
    claims = colour_ok & in_window     # a window is a predicted lamp's
    return (live_in & alone & ~(np.add.reduce(claims, axis=0) - claims > 0)
            & (gated <= HELD_GATE_FACTOR * take.gates[:, None]))


def shared_hue_error(det: Detection, hue_error: np.ndarray, expected: Expected,
                     take: TakeConstants, live_in: np.ndarray, seen: np.ndarray) -> np.ndarray:
    """The hue errors (15, n) a match is gated and costed by: hue_error, the lamp's gate for a
    candidate without hue, and at most the gate where the candidate may be either of two lamps'
    light (see match_costs). live_in (15, n): candidates inside the window of each lamp seen
    the frame before; seen (n,): in how many such windows."""
    gates = take.gates
    gated = np.where(np.isfinite(hue_error), hue_error, gates[:, None])
    shared = ((seen >= 2) & ~det.split).nonzero()[0]
    if shared.size:
        either = (between(hue_error[:, shared], expected.hues, live_in[:, shared])
                  & take.adjacent[:, :, None]).any(axis=1)
        gated[:, shared] = np.where(either, np.minimum(gated[:, shared], gates[:, None]),
                                    gated[:, shared])
    return gated


def _window_costs(xy: np.ndarray, allowed: np.ndarray, distance: np.ndarray,
                  hue_term: np.ndarray, expected: Expected) -> np.ndarray:
    """Cost of each window match allowed (15, n), BIG elsewhere (see match_costs)."""
    windows = expected.windows
    lamps, taken = allowed.nonzero()
    cost = np.full(allowed.shape, BIG)
    cost[lamps, taken] = ((distance[lamps, taken] / windows[lamps]) ** 2 + hue_term[lamps, taken]
                          + length_cost(xy[taken], lamps, expected.predicted, expected.lengths,
                                        windows)
                          + expected.doubt[lamps])
    return cost


def _block_blends(cost: np.ndarray, tier: np.ndarray, hue_error: np.ndarray,
                  expected: Expected, in_window: np.ndarray) -> None:
    """Where two live lamps' light overlaps, their colours add (red and green make yellow): a
    lamp unseen the frame before never takes such a blend for its own colour. Changes cost and
    tier in place."""
    lost = expected.lost
    if not lost.any():
        return
    options = np.logical_or.reduce(tier[lost], axis=0).nonzero()[0]
    if options.size:
        blend = options[blends(hue_error[:, options], expected.hues, in_window[:, options])]
        if blend.size:
            blocked = np.ix_(lost.nonzero()[0], blend)
            cost[blocked] = BIG
            tier[blocked] = 0


def reacquire_costs(pairs: Pairs, expected: Expected,
                    take: TakeConstants) -> tuple[np.ndarray, np.ndarray]:
    """Which lamps may re-acquire which of these k candidates (pairs: match_costs' measures,
    restricted to candidates outside every window of a lamp seen the frame before), and at what
    cost: ((15, k) bool, (15, k)).

    A re-acquisition needs the lamp's colour, the candidate within reach of the nearest known
    joint up the lamp's chain, at most MAX_REACQUIRE_HOPS segments up (segment-length
    consistency), within REACQUIRE_WINDOWS windows of the lamp's own prediction if it has one,
    and not that near the prediction of any other live lamp of a matching colour (a lamp lost for
    a frame keeps its claim on its own candidate), nor one the lamp has an alibi for while it
    has a prediction (pairs.alibis: see inherited_alibis); with take.rigid_trunk, a trunk lamp
    within reach of each neighbour seen the frame before (body.near_neighbours). A lamp not
    identified in frame 0
    (take.established False) never re-acquires a candidate whose colour matches an established
    lamp that is lost, nor a split centroid, nor a candidate off by more than NEW_LAMP_HUE_SHARE
    of its hue gate. It costs REACQUIRE_COST + the hue term + HOP_COST per segment beyond the
    first between the lamp and that joint + (distance to that joint / its reach)^2 + (distance
    to the prediction / the wider window)^2: more than any window match.
    """
    predicted, distance, colour_ok = expected.predicted, pairs.distance, pairs.colour_ok
    live = np.isfinite(predicted[:, 0])[:, None]
    wide = REACQUIRE_WINDOWS * expected.windows[:, None]
    within_wide = distance <= wide
    claims = colour_ok & within_wide
    claimed_by_other = claims.sum(axis=0)[None, :] - claims > 0
    again = colour_ok & (within_wide | ~live) & ~claimed_by_other & ~(pairs.alibis & live)
    if not again.any():     # a light far from every lamp of its colour (a corner LED)
        return again, np.full(again.shape, BIG)
    where, far, hops = anchors(predicted, take.reach)
    has_anchor = np.isfinite(far) & (hops <= MAX_REACQUIRE_HOPS)
    to_anchor = offsets(pairs.xy, where)[2]
    again &= has_anchor[:, None] & (to_anchor <= np.where(has_anchor, far, 0.0)[:, None])
    if take.rigid_trunk:
        again &= near_neighbours(pairs.xy, predicted, expected.lost, take.reach)
    established = take.established
    if again[~established].any():
        again &= ~(~established[:, None] & _doubtful(pairs, expected, take))
    with np.errstate(divide="ignore", invalid="ignore"):  # a zero reach costs inf: no match
        cost = (REACQUIRE_COST + pairs.hue_term + HOP_COST * np.maximum(hops - 1, 0)[:, None]
                + (to_anchor / np.where(has_anchor, far, 1.0)[:, None]) ** 2
                + np.where(live, (distance / wide) ** 2, 0.0))
    return again, cost


def _doubtful(pairs: Pairs, expected: Expected, take: TakeConstants) -> np.ndarray:
    """(15, k) bool: candidates a lamp first found after frame 0 must not start from.

    Never a candidate that a lost lamp of its colour, identified in frame 0, may be showing (a
    side view's far knee and the near wrist); nor a split centroid, nor a hue its palette's does
    not vouch for.
    """
    owed = (pairs.colour_ok & (take.established & expected.lost)[:, None]).any(axis=0)
    return (owed[None, :] | pairs.split[None, :]
            | (pairs.hue_error > NEW_LAMP_HUE_SHARE * take.gates[:, None]))


def inherited_alibis(xy: np.ndarray, before: np.ndarray, before_alibis: np.ndarray,
                     step: float) -> np.ndarray:
    """Which lamps have an alibi for each candidate, (15, n) bool.

    A lamp seen the frame before has an alibi for a candidate left untaken farther than
    REACQUIRE_WINDOWS windows from its prediction: it was elsewhere when that light showed.
    The alibi holds while the light stays in place, untaken: a candidate within step px of one
    left untaken the frame before (before, (k, 2) px; their alibis before_alibis, (15, k)) keeps
    its alibis. A hip hidden for a frame is not re-acquired on the sliver of the far elbow that
    showed at the body's edge 20 px away while the hip was still in view.
    """
    alibis = np.zeros((len(LAMPS), len(xy)), bool)
    if len(before) and len(xy):
        distance = offsets(xy, before)[2]
        nearest = distance.argmin(axis=0)
        same = (distance[nearest, np.arange(len(xy))] <= step).nonzero()[0]
        alibis[:, same] = before_alibis[:, nearest[same]]
    return alibis


def height_costs(det: Detection, height: np.ndarray, hue_ok: np.ndarray, cost: np.ndarray,
                 tier: np.ndarray, z: np.ndarray | None = None) -> None:
    """Give each candidate to the lamp whose expected image height it fits (height (15, 3):
    expected y and tolerance px, and 1 where the lamp claims candidates by its height; NaN: no
    expectation), among the claiming lamps whose colour it fits (hue_ok (15, n)): a lamp more
    than HEIGHT_GATE tolerances off may not take a candidate that another claiming lamp of a
    fitting colour is within one tolerance of (an arm's lamp stacked in front of the trunk in a
    side view, of its neighbour's colour); a lamp that claims none takes no candidate more than
    FAR_HEIGHT_GATE tolerances off (the far elbow on the near hip's light of the same hue).
    Allowed pairs cost HEIGHT_WEIGHT times
    (offset / tolerance)^2 more, counted up to HEIGHT_GATE. z: the candidates' height_offsets,
    if known. Changes cost and tier in place."""
    claims = height[:, 2, None] > 0
    if not len(det.xy):
        return
    if z is None:
        z = height_offsets(det.xy[:, 1], height)
    fits = hue_ok & (z <= 1.0) & claims
    other_fits = np.add.reduce(fits, axis=0)[None, :] - fits > 0
    known = np.isfinite(z) & (tier > 0)
    off = known & np.where(claims, (z > HEIGHT_GATE) & other_fits, z > FAR_HEIGHT_GATE)
    cost[known] += HEIGHT_WEIGHT * np.square(np.minimum(z[known], HEIGHT_GATE))
    cost[off] = BIG
    tier[off] = 0


def min_cost_matching(cost: np.ndarray) -> np.ndarray:
    """Candidate taken by each lamp (-1: none): the minimum-cost matching of allowed pairs.

    When no lamp has two allowed candidates and no candidate two allowed lamps, the allowed
    pairs are that matching; otherwise the assignment solver decides.
    """
    chosen = np.full(cost.shape[0], -1)
    rows, cols = (cost < BIG).nonzero()
    if len(set(rows.tolist())) == len(rows) and len(set(cols.tolist())) == len(cols):
        chosen[rows] = cols
        return chosen
    rows, cols = linear_sum_assignment(cost)
    keep = cost[rows, cols] < BIG
    chosen[rows[keep]] = cols[keep]
    return chosen
