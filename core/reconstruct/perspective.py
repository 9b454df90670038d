"""The camera as a level pinhole, so lamps nearer the camera are not read as limbs rotating.

One camera films all three takes, so one focal length serves all views: from the vertical field
of view (Settings.fov_deg) and the frame height. Each view's distance to the performer follows
from the performer's height and the head-to-ankles span in that view's base frame. The principal
point is the image centre (OpenCV pixels: origin at the centre of the top-left pixel).

World frame (docs/DESIGN.md): Z up, the subject faces -Y, +X is the subject's left. The front
camera stands on -Y looking +Y (image x = +X, image y = -Z); the right camera on -X looking +X
(image x = -Y, the subject's forward); the left camera on +X looking -X (image x = +Y). In every
view the base frame's waist defines the origin across the image (X = 0, or Y = 0 in a side
view).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..lamps import LAMP_INDEX
from .sync import SCALE_FRACTION, SCALE_LAMPS

#: The head lamp to the ankle lamps spans this fraction of the subject's height.
HEAD_TO_ANKLE_FRACTION = 0.95
#: Ankle lamps sit this fraction of the subject's height above the floor.
ANKLE_HEIGHT_FRACTION = 0.045


def focal_px(fov_deg: float, height: int) -> float:
    """Focal length in pixels of a camera with vertical field of view fov_deg."""
    return 0.5 * height / np.tan(np.radians(0.5 * fov_deg))


@dataclass(frozen=True)
class View:
    """One take's camera, fitted to its base frame.

    focal: focal length, px; centre: principal point (cx, cy), px; distance: metres from the
    camera to the performer's base position along the view axis; across0: the base waist's image
    x; camera_z: the camera's height above the floor, metres; azimuth: a side camera's turn
    about the performer's vertical axis off its +-90 degrees, radians, counter-clockwise seen
    from above (a performer turned clockwise in that take, against the front take, reads the
    same).
    """

    focal: float
    centre: tuple[float, float]
    distance: float
    across0: float
    camera_z: float
    azimuth: float = 0.0


def fit_view(base_xy: np.ndarray, width: int, height: int, fov_deg: float,
             subject_height: float) -> View:
    """A view fitted to a standing base frame: distance from the head-to-ankles span.

    Where the frame shows neither ankle, the span is read from the lowest lamps it shows
    below the head, the knees, hips or waist (sync.SCALE_LAMPS, at their SCALE_FRACTION of
    the span): a side take whose feet are hidden or out of its frame still gives depth."""
    f = focal_px(fov_deg, height)
    cx, cy = 0.5 * (width - 1), 0.5 * (height - 1)
    head = base_xy[LAMP_INDEX["head"]]
    ankles_y = np.nan
    for lamps in SCALE_LAMPS:
        low = base_xy[[LAMP_INDEX[n] for n in lamps], 1]
        if np.isfinite(low).any():
            ankles_y = head[1] + (np.nanmean(low) - head[1]) / SCALE_FRACTION[lamps]
            break
    span_px = max(ankles_y - head[1], 1.0)
    distance = f * HEAD_TO_ANKLE_FRACTION * subject_height / span_px
    ankle_z = ANKLE_HEIGHT_FRACTION * subject_height
    camera_z = ankle_z + (ankles_y - cy) * distance / f
    return View(f, (cx, cy), distance, float(base_xy[LAMP_INDEX["waist"], 0]), camera_z)


def front_to_world(view: View, xy: np.ndarray, forward: np.ndarray) -> np.ndarray:
    """World points (..., 3) from front-view pixels (..., 2) and each point's world Y (...).

    The point lies on its pixel's ray at distance (view.distance + Y) from the camera.
    """
    cx, cy = view.centre
    depth = view.distance + forward
    x = (xy[..., 0] - cx) * depth / view.focal - (view.across0 - cx) * view.distance / view.focal
    z = view.camera_z - (xy[..., 1] - cy) * depth / view.focal
    return np.stack([x, forward, z], axis=-1)


def front_pixels(view: View, points: np.ndarray) -> np.ndarray:
    """Front-view pixels (..., 2) of world points (..., 3): the inverse of front_to_world."""
    cx, cy = view.centre
    depth = view.distance + points[..., 1]
    u = cx + (view.focal * points[..., 0] + (view.across0 - cx) * view.distance) / depth
    v = cy - view.focal * (points[..., 2] - view.camera_z) / depth
    return np.stack([u, v], axis=-1)


def front_ray(view: View, xy: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The front camera's centre (3,) and the ray of each pixel (..., 3), so that
    front_to_world(view, xy, forward) == centre + (view.distance + forward) * ray."""
    cx, cy = view.centre
    centre = np.array([-(view.across0 - cx) * view.distance / view.focal, -view.distance,
                       view.camera_z])
    ray = np.stack([(xy[..., 0] - cx) / view.focal, np.ones(xy.shape[:-1]),
                    -(xy[..., 1] - cy) / view.focal], axis=-1)
    return centre, ray


def side_forward(view: View, side: str, xy: np.ndarray, lateral: np.ndarray) -> np.ndarray:
    """World Y of points seen by a side view, from their image x and world X (lateral).

    The right camera (on -X) sees a point at distance view.distance + X, the left camera (on +X)
    at view.distance - X, in the camera's own axes (turned by view.azimuth about the vertical);
    Y is measured from the base frame's waist.
    """
    cx, _ = view.centre
    a = (xy[..., 0] - cx) / view.focal
    b = (view.across0 - cx) * view.distance / view.focal
    c, s = np.cos(view.azimuth), np.sin(view.azimuth)
    if side == "right":
        return (-a * (view.distance + lateral * c) + b + lateral * s) / (c + a * s)
    return (a * (view.distance - lateral * c) - b + lateral * s) / (c + a * s)


def side_height(view: View, xy: np.ndarray, lateral: np.ndarray, side: str) -> np.ndarray:
    """World Z of points seen by a side view, from their image y and world X."""
    _, cy = view.centre
    along = lateral * np.cos(view.azimuth) \
        + side_forward(view, side, xy, lateral) * np.sin(view.azimuth)
    depth = view.distance + along if side == "right" else view.distance - along
    return view.camera_z - (xy[..., 1] - cy) * depth / view.focal
