"""A trunk lamp the front take never shows, placed as its partner's mirror image.

Lamps at joint centres hide behind the body: walking toward the front camera, the right hip's
lamp may stay behind the swinging hand and the pelvis for the whole take (the hard set's walk
shows it in no frame). The front sets every joint, so such a lamp cannot be left out; the
trunk is close to symmetric about its centre line, so a shoulder or hip is put where its
partner's offset from the centre-line lamp, reflected across the neck-waist line, says. The
frames so filled are 'interpolated', at MIRRORED_CONFIDENCE.
"""
from __future__ import annotations

import numpy as np

from ..lamps import INTERPOLATED, LAMP_INDEX, MISSING

#: Each trunk side lamp: its partner and the centre-line lamp it is mirrored about.
MIRRORED: dict[str, tuple[str, str]] = {
    "shoulder.R": ("shoulder.L", "neck"), "shoulder.L": ("shoulder.R", "neck"),
    "hip.R": ("hip.L", "waist"), "hip.L": ("hip.R", "waist"),
}
#: The confidence of a mirrored lamp-frame.
MIRRORED_CONFIDENCE = 0.3


def mirror_unseen(xy: np.ndarray, state: np.ndarray, confidence: np.ndarray,
                  never: list[str]) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[str]]:
    """xy (F, 15, 2), state (F, 15) and confidence (F, 15) with each lamp of `never` (found in
    no frame) that MIRRORED names put as its partner's mirror image, in the frames that place
    the partner, the neck and the waist. Returns copies and the lamps so placed."""
    xy, state, confidence = xy.copy(), state.copy(), confidence.copy()
    neck, waist = LAMP_INDEX["neck"], LAMP_INDEX["waist"]
    placed = []
    for name in never:
        if name not in MIRRORED:
            continue
        lamp = LAMP_INDEX[name]
        partner, centre = (LAMP_INDEX[n] for n in MIRRORED[name])
        known = (state[:, [partner, neck, waist]] != MISSING).all(axis=1)
        known &= np.isfinite(xy[:, [partner, neck, waist], 0]).all(axis=1)
        if not known.any():
            continue
        axis = xy[known, neck] - xy[known, waist]
        axis /= np.maximum(np.linalg.norm(axis, axis=1, keepdims=True), 1e-9)
        offset = xy[known, partner] - xy[known, centre]
        along = (offset * axis).sum(axis=1, keepdims=True) * axis
        xy[known, lamp] = xy[known, centre] + 2.0 * along - offset
        state[known, lamp] = INTERPOLATED
        confidence[known, lamp] = MIRRORED_CONFIDENCE
        placed.append(name)
    return xy, state, confidence, placed
