"""Tracks of a clip filmed at once by two or three cameras, exact but for a little noise: the
simultaneous mode's tests (core and add-on) without rendering."""
from pathlib import Path

import numpy as np

from lampcap.core.lamps import MEASURED, MISSING
from lampcap.core.synth import bvh, camera, motion
from lampcap.core.values import Track, VideoInfo

CLIP = Path(__file__).resolve().parents[1] / "sample_blend" / "mocap" / "13_29_clip.bvh"


def rig_tracks(starts: dict, rates: dict, views=("front", "left", "right"), noise=0.05,
               folder=None):
    """Tracks of the clip filmed at once by yawed, pitched cameras started at `starts` (s),
    and each camera's lamps (F, 15, 3) in the world. With `folder`, each take's video is
    written there too (black 640x360 MJPG frames, as many as the track has: a background
    for Blender's cameras)."""
    perf = motion.motion_from_bvh(bvh.read_bvh(CLIP))
    rig = camera.standard_rig(640, 360)
    yaw = {"front": 0.0, "left": 8.0, "right": -10.0}
    rng = np.random.default_rng(3)
    tracks, truth = {}, {}
    for view in views:
        base = rig[view]
        a = np.radians(yaw[view])
        turn = np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1.0]])
        look = turn @ np.asarray(base.look) + [0, 0, 0.05]
        cam = camera.Camera(tuple(turn @ np.asarray(base.position)), tuple(look),
                            42.0 if view == "left" else 40.0, 640, 360)
        times = starts[view] + np.arange(int((perf.duration - 1.0) * rates[view])) / rates[view]
        lamps = motion.lamp_positions_at(perf, np.clip(times, 0, None))
        xy, _ = camera.project(cam, lamps)
        xy = xy + rng.normal(0, noise, xy.shape)
        if view != "front":                  # the far side's limbs hide behind the body
            far = [i for i, n in enumerate(motion.LAMPS)
                   if n.endswith(".R" if view == "left" else ".L")]
            xy[:, far] = np.nan
        state = np.where(np.isfinite(xy[..., 0]), MEASURED, MISSING).astype(np.uint8)
        path = f"{view}.mp4" if folder is None else _black_video(Path(folder) / f"{view}.avi",
                                                                 len(xy), rates[view])
        info = VideoInfo(path, rates[view], 640, 360, len(xy))
        tracks[view] = Track(view, info, xy, state, np.zeros(15))
        truth[view] = lamps
    return tracks, truth


def _black_video(path: Path, frames: int, fps: float) -> str:
    """A real MJPG video of `frames` black 640x360 frames at `path`."""
    import cv2

    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), fps, (640, 360))
    black = np.zeros((360, 640, 3), np.uint8)
    for _ in range(frames):
        writer.write(black)
    writer.release()
    return str(path)


def rigid_error_cm(est, ref):
    """Each point's distance (cm) to its truth after the one rigid motion that best aligns
    the whole of est (..., 3) with ref."""
    a, b = est.reshape(-1, 3), ref.reshape(-1, 3)
    ma, mb = a.mean(0), b.mean(0)
    u, _, vt = np.linalg.svd((a - ma).T @ (b - mb))
    R = vt.T @ np.diag([1, 1, np.sign(np.linalg.det(vt.T @ u.T))]) @ u.T
    return 100 * np.linalg.norm((est - ma) @ R.T + mb - ref, axis=-1)
