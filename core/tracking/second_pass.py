"""Track the side takes again, with the front's help (paper 3.6: front and side joints are also
matched by colour and position).

The first pass tracks every take on its own. A side view loses its lamps where they stack: an
arm's lamps pass in front of the trunk, a hidden shoulder comes back on the elbow's light of a
neighbouring colour. Once the side take is synchronised with the front (reconstruct.sync), the
front says how high each lamp is at that moment (heights.height_prior), and the side take is
tracked once more with it: a candidate goes to the lamp whose colour and height it fits, and a
lost lamp is found again where the front says it is (Tracker.step's height).
"""
from __future__ import annotations

import numpy as np

from ..reconstruct.modes import hold_missing
from ..reconstruct.sync import sync_map
from ..settings import Settings
from ..values import Track
from .heights import height_prior
from .views import Progress, track_take

#: The capture modes whose side takes are separate performances synchronised with the front.
SYNCED_MODES = ("fused", "paper")


def side_heights(front: Track, side: Track) -> np.ndarray:
    """The side take's expected lamp heights from the front's (heights.height_prior), through
    the sync map of the two first-pass tracks, (G, 15, 3)."""
    xy, _ = hold_missing(front.xy)
    path, _ = sync_map(xy, side.xy, side.view)
    return height_prior(front.xy, front.state, side.xy, side.state, path, side.view)


def retrack_sides(tracks: dict[str, Track], settings: Settings,
                  progress: Progress | None = None) -> dict[str, Track]:
    """The tracks with each side take tracked again with the front's heights (side_heights);
    unchanged in modes other than SYNCED_MODES. progress: as track_take's (a second pass counts
    the side take's frames again)."""
    if settings.mode not in SYNCED_MODES:
        return tracks
    out = dict(tracks)
    for view in ("left", "right"):
        if view in tracks:
            side = tracks[view]
            out[view], _ = track_take(side.info, view, settings, progress,
                                      heights=side_heights(tracks["front"], side))
    return out
