"""Simultaneous takes: one performance filmed at once by two or three cameras started by hand.

:func:`make_simultaneous_takes` performs a stretch of a recording once (a lead-in standing
still, optionally the calibration pose held imperfectly and eased out of, sway), draws each
camera's placement as core.synth.footage does for the harder set (azimuth off 90 degrees,
pitch, roll, distance, height), its start (the front camera at 0 s of the world clock, each
other one `offset_s` later or earlier: 0.3-2 s, never a whole number of frames) and its frame
rate (30 or 29.97), and renders and encodes every take (core.synth.room). The truth file holds:

=====================  =================  ==================================================
key                    shape              meaning
=====================  =================  ==================================================
views                  (C,) str           the views filmed ("front" first)
fps_v                  ()                 take v's frame rate
start_s_v              ()                 world time of take v's frame 0, seconds
side_frame_v           (F_front,)         fractional frame of take v showing each front
                                          frame's instant (v a side view)
joints_v, xy_v,        (F_v, 15, ...)     world lamps at each frame's mid-exposure, their
depth_v, visible_v                        pixels, depths and visibility in take v
camera_v, K_v, R_v,    (12,) (3,3) ...    take v's camera (core.synth.camera.Camera)
t_v, camera_angles_v
joints                 (F_front, 15, 3)   the front take's lamps (the reference timeline)
subject_height_m       ()                 floor to the head lamp in the recording's rest pose
=====================  =================  ==================================================
"""
from __future__ import annotations

import json
from dataclasses import asdict, dataclass, replace
from pathlib import Path

import numpy as np

from ..lamps import DEFAULT_PALETTE, LAMPS
from .bvh import Bvh
from .footage import Footage, draw_lamps, draw_take, place
from .footage_takes import Section, render_camera, rest_height
from .motion import ease_from, lamp_positions_at, motion_from_bvh
from .poses import imperfect_calibration, sway


@dataclass(frozen=True)
class Simultaneous:
    """What is drawn for a simultaneous capture besides the footage recipe's cameras and looks.

    views: the cameras ("front" first; two or three). offset_s: (low, high) of each other
    camera's start against the front's, seconds, with a random sign. rates: the frame rates a
    camera may run at (each drawn from them; the front runs at the first). fov_x_deg: (low,
    high) of each camera's horizontal field of view, degrees, drawn on its own (a phone's main
    camera: 24-28 mm equivalent, 65-74 degrees across a 3:2 frame, less with video
    stabilisation's crop; its vertical one follows from the frame's aspect: 36-43 degrees at
    16:9, 46-55 at 4:3; the recipe's fov_y_deg is not used). tail_s: (low, high)
    seconds each camera keeps filming after the motion ends. calibration: start in the
    calibration pose held imperfectly (else the motion's own first pose).
    """

    views: tuple[str, ...] = ("front", "left", "right")
    offset_s: tuple[float, float] = (0.3, 2.0)
    rates: tuple[float, ...] = (30.0, 30000 / 1001)
    fov_x_deg: tuple[float, float] = (60.0, 70.0)
    tail_s: tuple[float, float] = (0.2, 0.8)
    calibration: bool = True


def make_simultaneous_takes(bvh: Bvh, section: Section, out_dir: str | Path, recipe: Footage,
                            plan: Simultaneous = Simultaneous(), *,
                            size: tuple[int, int] = (640, 360), seed: int = 0) -> Path:
    """Render the simultaneous takes of `section` into out_dir (<view>.mp4 and truth.npz).

    recipe supplies the camera placement, the lamps' gains and hues, each take's look, motion
    blur and encoding (core.synth.footage.Footage; its performance keys are not used). Returns
    the truth file's path (keys in the module docstring).
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(seed)
    palette = dict(DEFAULT_PALETTE)
    gains, hues = draw_lamps(recipe, palette, rng)
    draws = {view: draw_take(recipe, view, rng) for view in plan.views}
    motion = motion_from_bvh(bvh, section.start_s, section.end_s,
                             neck_forward_m=recipe.neck_forward_m)
    first = draws["front"]
    if plan.calibration:
        start = imperfect_calibration(motion.lamps[0], first.arm_angles_deg,
                                      first.arm_forward_deg)
        motion = ease_from(start, motion, recipe.calibration_blend_s)
    lead_in = first.plan.lead_in_s
    starts = {"front": 0.0}
    rates = {"front": float(plan.rates[0])}
    for view in plan.views[1:]:
        starts[view] = float(rng.choice([-1, 1]) * rng.uniform(*plan.offset_s))
        rates[view] = float(rng.choice(plan.rates))
    end = lead_in + motion.duration
    height = rest_height(bvh)

    def world(times):
        perf = np.clip(np.asarray(times) - lead_in, 0.0, motion.duration)
        lamps = sway(lamp_positions_at(motion, perf), np.asarray(times), first.sway)
        return place(lamps, first.turn_deg, first.shift_m)

    truth = {"views": np.array(plan.views), "image_size": np.array(size),
             "lamps": np.array(LAMPS), "subject_height_m": np.float64(height),
             "lamp_gain": gains, "lamp_hue": hues,
             "recipe": np.array(json.dumps({"footage": asdict(recipe), "plan": asdict(plan),
                                            "seed": seed, "section": asdict(section),
                                            "size": list(size)}))}
    lens = np.random.default_rng([seed, 17])      # its own draws: the rest stays as it was
    for view in plan.views:
        fov_x = np.radians(lens.uniform(*plan.fov_x_deg))
        fov_y = float(np.degrees(2 * np.arctan(np.tan(0.5 * fov_x) * size[1] / size[0])))
        begin = starts[view]
        stop = end + rng.uniform(*plan.tail_s)
        n = int(np.floor((stop - begin) * rates[view]))
        times = begin + np.arange(n) / rates[view]
        truth.update(_render(out_dir, view, times, rates[view], world, draws[view],
                             replace(recipe, fov_y_deg=fov_y), size, height, gains, hues, rng))
        truth[f"fps_{view}"] = np.float64(rates[view])
        truth[f"start_s_{view}"] = np.float64(begin)
    front_times = truth["start_s_front"] + np.arange(len(truth["joints_front"])) / rates["front"]
    for view in plan.views[1:]:
        truth[f"side_frame_{view}"] = (front_times - truth[f"start_s_{view}"]) * rates[view]
    truth["joints"] = truth["joints_front"]
    path = out_dir / "truth.npz"
    np.savez_compressed(path, **truth)
    return path


def _render(out_dir, view, times, fps, world, draw, recipe, size, height, gains, hues, rng):
    """Frame, render and encode one camera's take of the world's lamps at `times`."""
    k = max(recipe.blur_samples, 1)
    spread = (np.linspace(-0.5, 0.5, k) if k > 1 else np.zeros(1)) * draw.exposure / fps
    n = len(times)
    poses = world((times[:, None] + spread[None]).ravel()).reshape(n, k, len(LAMPS), 3)
    middle = world(times)
    camera, factor, xy, depth, visible = render_camera(
        out_dir / f"{view}.mp4", fps, middle, poses, np.ones(n), draw, recipe, size, height,
        gains, hues, rng)
    return {f"camera_{view}": camera.to_array(), f"K_{view}": camera.K, f"R_{view}": camera.R,
            f"t_{view}": camera.t, f"xy_{view}": xy, f"depth_{view}": depth,
            f"visible_{view}": visible, f"joints_{view}": middle,
            f"camera_angles_{view}": np.array([draw.azimuth_deg, draw.pitch_deg,
                                               draw.roll_deg]),
            f"distance_factor_{view}": np.float64(factor), f"crf_{view}": np.int64(draw.crf)}
