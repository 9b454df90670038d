"""The simultaneous mode as core.reconstruct.modes calls it: joints, sync maps, report details."""
from __future__ import annotations

import numpy as np

from .solve import joints_simultaneous
from ..settings import Settings
from ..values import Track


def simultaneous_details(tracks: dict[str, Track], settings: Settings):
    """(joints (F, 15, 3), sync maps, details for the report) of takes filmed at once: each
    camera's focal length, field of view, position, reprojection RMS, and each side camera's
    offset (seconds and frames) and frame-rate ratio against the front camera. The reprojection
    RMS is that of the observations the solve kept, their share of those measured beside it,
    and the RMS of all measured (solve._reprojection)."""
    present = {v: t for v, t in tracks.items() if t is not None}
    result = joints_simultaneous(present, settings.subject_height, settings.fov_deg,
                                 settings.base_frame)
    fps = present["front"].info.fps
    cameras = {}
    for view, cam in result["cameras"].items():
        height = present[view].info.height
        cameras[view] = {
            "focal_px": round(cam.f, 2),
            "fov_deg": round(float(np.degrees(2 * np.arctan(0.5 * height / cam.f))), 3),
            "position_m": np.round(cam.position, 4).tolist(),
            "rotation": np.round(cam.R, 6).tolist(),
            "reprojection_rms_px": round(result["reprojection"][view]["rms_px"], 4),
            "reprojection_kept_share": round(result["reprojection"][view]["kept_share"], 4),
            "reprojection_rms_all_px": round(result["reprojection"][view]["rms_all_px"], 4)}
    for view in result["offset_frames"]:
        side_fps = present[view].info.fps
        cameras[view]["offset_s"] = round(result["offset_frames"][view] / side_fps, 5)
        cameras[view]["offset_frames"] = round(result["offset_frames"][view], 4)
        cameras[view]["frame_rate_ratio"] = round(result["rate"][view] * fps / side_fps, 7)
    details = {"cameras": cameras,
               "single_view_share": round(result["single_view"], 4),
               "unseen_share": round(result["unseen"], 4),
               "side_frames": result["side_frames"]}
    return result["joints"], result["maps"], details
