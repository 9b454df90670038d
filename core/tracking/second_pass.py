"""Track the side takes again, with the front's help (paper 3.6: front and side joints are also
matched by colour and position).

The first pass tracks every take on its own. A side view loses its lamps where they stack: an
arm's lamps pass in front of the trunk, a hidden shoulder comes back on the elbow's light of a
neighbouring colour. Once the side take is synchronised with the front (reconstruct.sync), the
front says how high each lamp is at that moment (heights.height_prior), and the side take is
tracked once more with it: a candidate goes to the lamp whose colour and height it fits, and a
lost lamp is found again where the front says it is (Tracker.step's height), in its window
even on a light of a mixed hue (its own merged with an arm lamp's passing in front of it) where
no lamp's colour fits that light at its height. The opening's identification is checked by the
heights first (heights.height_checked): a lamp identified on a light well off its height that a
lamp of a close colour is expected at (a hidden shoulder on the elbow's light) starts
unidentified.
"""
from __future__ import annotations

import hashlib

import numpy as np

from ..files.cache import cached_track
from ..reconstruct.modes import SYNCED_MODES, hold_missing, sync_scales
from ..reconstruct.sync import sync_map
from ..settings import Settings
from ..values import Track
from .heights import height_prior
from .views import Progress, Reading, track_take


def side_heights(front: Track, side: Track) -> np.ndarray:
    """The side take's expected lamp heights from the front's (heights.height_prior), through
    the sync map of the two first-pass tracks, (G, 15, 3)."""
    xy, _ = hold_missing(front.xy)
    path, _ = sync_map(xy, side.xy, side.view, sync_scales(front, side))
    return height_prior(front.xy, front.state, side.xy, side.state, path, side.view)


def empty_readings(settings: Settings) -> dict[str, Reading]:
    """An empty Reading per side take, for track_views to keep their detections in, where
    retrack_sides will track them again (SYNCED_MODES); none otherwise."""
    return {view: Reading() for view in ("left", "right")} if settings.mode in SYNCED_MODES else {}


def retrack_sides(tracks: dict[str, Track], settings: Settings,
                  progress: Progress | None = None,
                  readings: dict[str, Reading] | None = None,
                  cache_dir: str | None = None) -> dict[str, Track]:
    """The tracks with each side take tracked again with the front's heights (side_heights);
    unchanged in modes other than SYNCED_MODES. A side take's detections come from its
    complete Reading in readings (empty_readings, filled by track_views), else from decoding it
    again. progress: as track_take's, while a take is tracked again (a second pass counts its
    frames again). cache_dir: as track_views'; the second pass is cached under the digest of
    the heights it was given (files.cache.track_key), and a hit reports no progress."""
    if settings.mode not in SYNCED_MODES:
        return tracks
    out = dict(tracks)
    for view in ("left", "right"):
        if view not in tracks:
            continue
        side = tracks[view]
        heights = side_heights(tracks["front"], side)

        def compute(view=view, side=side, heights=heights):
            return track_take(side.info, view, settings, progress, heights=heights,
                              reading=(readings or {}).get(view))

        if cache_dir is None:
            out[view], _ = compute()
        else:
            given = hashlib.blake2b(np.ascontiguousarray(heights).tobytes(),
                                    digest_size=16).hexdigest()
            out[view], _, _ = cached_track(side.info, view, settings, cache_dir, compute,
                                           given=given)
    return out
