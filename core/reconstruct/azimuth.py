"""How far each side camera stands off its 90 degrees, read from the bones' constant lengths.

A side camera turned about the performer by an angle (or a performer turned against the front
take by it) mixes the performer's left-right into what the side take reads as forward-back:
read as if square, a bone swinging sideways seems to grow and shrink. Each side view's
azimuth (perspective.View.azimuth) is the one, on a grid, under which the bones on its side
keep their lengths best across the take, each bone counted by its spread relative to its own
spread read square, so that a bone a wrong track stretches does not outweigh the rest.

A shallow minimum is noise as much as a turn (pixel noise, a focal length assumed wrong, a
misidentified lamp all move it a few degrees): the azimuth found is shrunk toward 0 the more,
the less of the square spread it removes (SHRINK), instead of a gate on its depth that flips
the whole estimate to 0 at a frame's change of sync. A body travelling toward the front camera
makes a false minimum that the two halves of the take place on opposite sides of 0: the turn
is 0 where they do. A half that finds no minimum of its own (standing still) has no say.
A segment seen in a small share of the frames (MIN_SHARE) has no say either: a few poses of
the motion, weighing as much as a segment seen all along, can move the minimum whatever the
turn (jacks_single_calib_320's upper_arm.L, 16 frames of 182 in four short stretches once its
shoulder is found by its height, each within 2 px of the truth: -5.8 -> 0.0 against a true
-7.6).
"""
from __future__ import annotations

from dataclasses import replace

import numpy as np

from . import perspective
from ..lamps import AXES, CHILDREN, LAMPS, SIDE_VIEW_OF

#: The azimuths tried, radians: +-30 degrees in steps of half a degree.
GRID = np.radians(np.arange(-30.0, 30.01, 0.5))
#: A minimum keeping FLAT_FROM of the square spread or less is taken as it is; above that, the
#: azimuth is moved toward 0 by up to SHRINK (radians), growing with the square of the share
#: of the way from FLAT_FROM to 1 (a flat spread: 1).
SHRINK = np.radians(10.0)
FLAT_FROM = 0.7
#: A half of the take whose own minimum keeps more than this of its square spread finds no
#: turn and has no say.
HALF_FLAT = 0.95
#: A segment takes part when its two lamps are seen together in this many frames or more...
MIN_FRAMES = 10
#: ...and in this share of the frames fitted or more.
MIN_SHARE = 0.1


def length_spread(front_xy: np.ndarray, front: perspective.View, side_xy: np.ndarray,
                  view: perspective.View, side: str, azimuths: np.ndarray) -> np.ndarray:
    """How much the bones' 3D lengths vary across the take under each of `azimuths` (A,),
    (A,): the mean over the segments on this side (SIDE_VIEW_OF) of the mean absolute
    deviation of each one's length from its median, as a share of that segment's deviation
    read square (azimuth 0), when the side take reads forward-back through `view` turned by
    that azimuth and the front take left-right and height. side_xy (F, 15, 2): the side
    take's lamps at each front frame, NaN where unseen. NaN where no segment takes part
    (MIN_FRAMES, MIN_SHARE) or the spread at 0 is 0."""
    azimuths = np.asarray(azimuths, float)
    tried = np.append(azimuths, 0.0)                                # the last: square
    turned = replace(view, azimuth=tried[:, None, None])
    forward = np.zeros((len(tried),) + front_xy.shape[:2])
    for _ in range(2):      # the depth moves each lamp on its front ray: read it once more
        points = perspective.front_to_world(front, front_xy, forward)
        forward = perspective.side_forward(turned, side, side_xy, points[..., 0])
    points = perspective.front_to_world(front, front_xy, forward)
    own = [s for s, c in enumerate(CHILDREN) if SIDE_VIEW_OF[LAMPS[c]] == side]
    lengths = np.linalg.norm(points[..., CHILDREN[own], :] - points[..., AXES[own], :], axis=-1)
    least_frames = max(MIN_FRAMES, MIN_SHARE * len(front_xy))
    spreads = []
    for column in np.moveaxis(lengths, -1, 0):                      # (A + 1, F) per segment
        column = column[:, np.isfinite(column[0])]                  # the same frames for all A
        if column.shape[1] >= least_frames:
            median = np.median(column, axis=1, keepdims=True)
            deviation = np.mean(np.abs(column - median), axis=1)
            if deviation[-1] > 0:
                spreads.append(deviation[:-1] / deviation[-1])
    if not spreads:
        return np.full(len(azimuths), np.nan)
    return np.stack(spreads, axis=1).mean(axis=1)


def _minimum(front_xy, front, side_xy, view, side) -> tuple[float, float]:
    """The GRID azimuth of least length_spread and that least spread; (NaN, NaN) where no
    segment takes part."""
    spread = length_spread(front_xy, front, side_xy, view, side, GRID)
    if not np.isfinite(spread).any():
        return np.nan, np.nan
    best = int(np.nanargmin(spread))
    return float(GRID[best]), float(spread[best])


def side_azimuth(front_xy: np.ndarray, front: perspective.View, side_xy: np.ndarray,
                 view: perspective.View, side: str) -> float:
    """The side view's azimuth (radians) under which its bones keep their lengths best
    (length_spread, on GRID) over the take, moved toward 0 where that minimum is shallow
    (SHRINK, FLAT_FROM); 0 where a half of the take with a minimum of its own (HALF_FLAT)
    places it on the other side of 0, or where no segment takes part."""
    whole, least = _minimum(front_xy, front, side_xy, view, side)
    if not np.isfinite(whole):
        return 0.0
    half = len(front_xy) // 2
    found = [whole]
    for part in (slice(0, half), slice(half, None)):
        azimuth, spread = _minimum(front_xy[part], front, side_xy[part], view, side)
        if np.isfinite(azimuth) and spread <= HALF_FLAT:
            found.append(azimuth)
    if not (all(a > 0 for a in found) or all(a < 0 for a in found)):
        return 0.0
    flatness = np.clip((least - FLAT_FROM) / (1.0 - FLAT_FROM), 0.0, 1.0)
    return float(np.sign(whole) * max(abs(whole) - SHRINK * flatness ** 2, 0.0))
