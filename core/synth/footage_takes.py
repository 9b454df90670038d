"""Three footage takes of a real recording, written as videos with their ground truth.

:func:`make_footage_takes` draws a capture from a :class:`~.footage.Footage` recipe and a seed
(core.synth.footage), performs each take (core.synth.trials, core.synth.poses), frames and
renders it (core.synth.room) and encodes it like a phone would. The truth file holds every key
core.synth.takes writes (so :func:`~.takes.load_truth` and :func:`~.takes.true_sync` read it),
with these meanings where they differ:

=====================  =================  ==================================================
key                    shape              meaning
=====================  =================  ==================================================
perf_time_v            (F_v,)             the instant of the FRONT's performance this frame
                                          shows (the same phase of the matching cycle, for
                                          different performances), seconds; 0 in the lead-in
plan_v                 (5,)               the take's lead-in and gentle warp (TakePlan)
joints                 (F_front, 15, 3)   the front take's world lamps (its own placement)
=====================  =================  ==================================================

and these new ones (v in front/left/right):

=====================  =================  ==================================================
recipe                 () str             JSON: the Footage recipe, seed, section, source
subject_height_m       ()                 floor to the head lamp in the recording's rest pose
lamp_gain              (15,)              each lamp's brightness against the others
lamp_hue               (15,)              each lamp's true hue, degrees (palette + offset)
cycle_starts           (C+1,)             cycle starts found in the section, seconds of it
joints_v               (F_v, 15, 3)       world lamps of take v at each frame's mid-exposure
source_time_v          (F_v,)             seconds of the section each frame shows (NaN in a
                                          calibration pose or the ease out of it)
trial_v                (5,)               Trial.to_array(): stretch, pace, first cycle, cycles
camera_angles_v        (3,)               azimuth, pitch, roll of the camera, degrees
distance_factor_v      ()                 camera distance / the distance filling `fill`
turn_v, shift_v        () (2,)            the performer turned (deg) and moved (m, x y)
sway_v                 (14,)              Sway.to_array()
arm_angles_v           (4,)               calibration arms: angle R, L; forward R, L (deg)
look_v                 (8,)               room, floor, body, noise, white balance B G R,
                                          exposure share of the frame time
crf_v, fade_in_s_v     () ()              x264 quality and fade-in seconds
=====================  =================  ==================================================
"""
from __future__ import annotations

import json
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from ..lamps import DEFAULT_PALETTE, LAMPS, VIEWS
from .bvh import Bvh
from .encode import VideoWriter
from .footage import Footage, TakeDraw, draw_lamps, draw_take, framed_camera, place
from .motion import Motion, ease_from, lamp_positions_at, motion_from_bvh
from .poses import imperfect_calibration, sway
from .room import footage_frame, noise_bank, noise_sample, room_image
from .takes import performance_times
from .trials import Trial, canonical_times, cycle_starts, different_trials, phase_of


@dataclass(frozen=True)
class Section:
    """A stretch of a recording in which one motion is performed, once or over and over.

    start_s, end_s: seconds of the recording (end None: its last frame). cycle_lamps and
    cycle_axis: what marks its cycles (core.synth.trials.cycle_signal; default every lamp's
    first principal component).
    """

    start_s: float
    end_s: float | None
    cycle_lamps: tuple[str, ...] = ()
    cycle_axis: int | None = None


def rest_height(bvh: Bvh) -> float:
    """Floor to head lamp of the recording's rest pose, metres (the subject's height)."""
    rest = Bvh(bvh.joints, bvh.frame_time, np.zeros((1, bvh.motion.shape[1])))
    return float(motion_from_bvh(rest).lamps[0, LAMPS.index("head"), 2])


def plan_trials(recipe: Footage, whole: Motion, section: Section,
                rng: np.random.Generator) -> tuple[dict[str, Trial], np.ndarray]:
    """Each view's Trial of the section, and the section's cycle starts."""
    if recipe.performances == "single":
        return {v: Trial(0.0, whole.duration) for v in VIEWS}, np.array([0.0, whole.duration])
    starts = cycle_starts(whole, section.cycle_lamps, section.cycle_axis)
    limit = float(phase_of(starts, [whole.duration])[0])
    return different_trials(starts, VIEWS, recipe.cycles, recipe.start_phase, recipe.pace,
                            recipe.extra_cycle, rng, limit), starts


def make_footage_takes(bvh: Bvh, section: Section, out_dir: str | Path, recipe: Footage, *,
                       size: tuple[int, int] = (640, 360), fps: float = 30.0, seed: int = 0,
                       palette: dict[str, float] | None = None, source: str = "") -> Path:
    """Render the front, left and right footage takes of `section` and write their truth.

    Parameters
    ----------
    bvh:
        The recording (CMU conversions: see core.synth.motion).
    section:
        The stretch of it to perform.
    out_dir:
        Folder for front.mp4, left.mp4, right.mp4 and truth.npz; created.
    recipe:
        What is drawn and from which ranges.
    size, fps:
        Frame size and rate of every take (the same camera films them all).
    seed:
        Seeds every draw and the sensor noise.
    palette:
        The hues the lamps are meant to have (default DEFAULT_PALETTE); each is off by the
        recipe's hue offset.
    source:
        Free text stored with the truth.

    Returns
    -------
    pathlib.Path
        The truth file (keys in the module docstring).
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(seed)
    palette = dict(DEFAULT_PALETTE if palette is None else palette)
    gains, hues = draw_lamps(recipe, palette, rng)
    draws = {view: draw_take(recipe, view, rng) for view in VIEWS}
    whole = motion_from_bvh(bvh, section.start_s, section.end_s,
                            neck_forward_m=recipe.neck_forward_m)
    trials, starts = plan_trials(recipe, whole, section, rng)
    height = rest_height(bvh)
    truth: dict[str, np.ndarray] = {
        "fps": np.float64(fps), "image_size": np.array(size), "lamps": np.array(LAMPS),
        "palette": np.array([palette[name] for name in LAMPS], float), "views": np.array(VIEWS),
        "source": np.array(source), "subject_height_m": np.float64(height),
        "lamp_gain": gains, "lamp_hue": hues, "cycle_starts": starts,
        "recipe": np.array(json.dumps({"footage": asdict(recipe), "seed": seed,
                                       "section": asdict(section), "source": source,
                                       "size": list(size), "fps": fps})),
    }
    blends = {}
    for view in VIEWS:
        performance, blends[view] = _performance(bvh, section, recipe, trials[view], draws[view])
        truth.update(_write_take(out_dir, view, performance, draws[view], recipe, size, fps,
                                 height, gains, hues, rng))
        truth[f"trial_{view}"] = trials[view].to_array()
    for view in VIEWS:
        truth[f"perf_time_{view}"], truth[f"source_time_{view}"] = _timelines(
            truth[f"perf_time_{view}"], trials[view], trials["front"], blends[view],
            blends["front"], starts, recipe.performances == "single")
    truth["joints"] = truth["joints_front"]
    path = out_dir / "truth.npz"
    np.savez_compressed(path, **truth)
    return path


def _performance(bvh: Bvh, section: Section, recipe: Footage, trial: Trial,
                 draw: TakeDraw) -> tuple[Motion, float]:
    """The take's Motion (paced, with its first pose) and the seconds of calibration pose and
    ease at its start (0 for a natural first pose)."""
    motion = motion_from_bvh(bvh, section.start_s + trial.start_s,
                             section.start_s + trial.end_s, neck_forward_m=recipe.neck_forward_m)
    motion = Motion(motion.fps * trial.pace, motion.lamps)
    if recipe.first_pose == "natural":
        return motion, 0.0
    start = imperfect_calibration(motion.lamps[0], draw.arm_angles_deg, draw.arm_forward_deg)
    eased = ease_from(start, motion, recipe.calibration_blend_s)
    return eased, (len(eased.lamps) - len(motion.lamps)) / motion.fps


def _write_take(out_dir: Path, view: str, performance: Motion, draw: TakeDraw, recipe: Footage,
                size: tuple[int, int], fps: float, height: float, gains: np.ndarray,
                hues: np.ndarray, rng: np.random.Generator) -> dict[str, np.ndarray]:
    """Perform, frame, render and encode one take; its truth arrays (perf_time_v is the take's
    own performance time here: make_footage_takes maps it to the front's)."""
    perf = performance_times(draw.plan, fps, performance.duration)
    n = len(perf)
    frames = np.arange(n)
    k = max(recipe.blur_samples, 1)
    offsets = (np.linspace(-0.5, 0.5, k) if k > 1 else np.zeros(1)) * draw.exposure
    instants = (frames[:, None] + offsets[None]).ravel()            # in frames, (n * k,)
    poses = lamp_positions_at(performance, np.interp(instants, frames, perf))
    poses = place(sway(poses, instants / fps, draw.sway), draw.turn_deg, draw.shift_m)
    poses = poses.reshape(n, k, len(LAMPS), 3)
    middle = place(sway(lamp_positions_at(performance, perf), frames / fps, draw.sway),
                   draw.turn_deg, draw.shift_m)
    fades = (np.minimum(1.0, frames / fps / draw.fade_in_s) if draw.fade_in_s > 0
             else np.ones(n))
    video = f"{view}.mp4"
    camera, factor, xy, depth, visible = render_camera(
        out_dir / video, fps, middle, poses, fades, draw, recipe, size, height, gains, hues, rng)
    look = draw.look
    return {
        f"camera_{view}": camera.to_array(), f"K_{view}": camera.K, f"R_{view}": camera.R,
        f"t_{view}": camera.t, f"video_{view}": np.array(video),
        f"plan_{view}": draw.plan.to_array(),
        f"lead_in_frames_{view}": np.int64(np.count_nonzero(perf == 0.0)),
        f"perf_time_{view}": perf, f"xy_{view}": xy, f"depth_{view}": depth,
        f"visible_{view}": visible, f"joints_{view}": middle,
        f"camera_angles_{view}": np.array([draw.azimuth_deg, draw.pitch_deg, draw.roll_deg]),
        f"distance_factor_{view}": np.float64(factor),
        f"turn_{view}": np.float64(draw.turn_deg), f"shift_{view}": np.array(draw.shift_m),
        f"sway_{view}": draw.sway.to_array(),
        f"arm_angles_{view}": np.array([*draw.arm_angles_deg, *draw.arm_forward_deg]),
        f"look_{view}": np.array([look.room_level, look.floor_level, look.body_level,
                                  look.noise_sigma, *look.white_balance, draw.exposure]),
        f"crf_{view}": np.int64(draw.crf), f"fade_in_s_{view}": np.float64(draw.fade_in_s),
    }


def render_camera(path: Path, fps: float, middle: np.ndarray, poses: np.ndarray,
                  fades: np.ndarray, draw: TakeDraw, recipe: Footage, size: tuple[int, int],
                  height: float, gains: np.ndarray, hues: np.ndarray, rng: np.random.Generator):
    """Frame one camera on the lamps and render, encode and write its take.

    middle (F, 15, 3) are the lamps at each frame's instant (the truth), poses (F, k, 15, 3) at
    the exposure's k instants (motion blur), fades (F,) each frame's light (a fade-in). Returns
    (camera, the distance factor it was moved back by, true xy (F, 15, 2), depth (F, 15),
    visible (F, 15)).
    """
    n = len(middle)
    camera, factor = framed_camera(draw, size, height, recipe.fov_y_deg, recipe.fill, poses)
    look = draw.look
    room = room_image(camera, look, draw.shift_m)
    bank = noise_bank(camera, look.noise_sigma, rng)
    xy, depth = np.empty((n, len(LAMPS), 2)), np.empty((n, len(LAMPS)))
    visible = np.empty((n, len(LAMPS)), bool)
    with VideoWriter(path, fps, size, "h264", draw.crf, recipe.preset) as writer:
        for f in range(n):
            image, frame_truth = footage_frame(camera, middle[f], poses[f], hues, gains, look,
                                               room, rng, float(fades[f]),
                                               noise_sample(bank, camera, rng))
            writer.write(image)
            xy[f], depth[f], visible[f] = frame_truth.xy, frame_truth.depth, frame_truth.visible
    return camera, factor, xy, depth, visible


def _timelines(perf: np.ndarray, trial: Trial, front: Trial, blend_s: float, front_blend_s: float,
               starts: np.ndarray, single: bool) -> tuple[np.ndarray, np.ndarray]:
    """(perf_time, source_time) of a take's frames from its own performance times `perf`:
    the front's matching performance time, and the seconds of the section shown."""
    moving = perf >= blend_s
    source = np.where(moving, trial.start_s + (perf - blend_s) * trial.pace, np.nan)
    if single:
        return perf, source
    canonical = np.where(perf > 0, perf * (front_blend_s / blend_s if blend_s > 0 else 1.0), 0.0)
    if moving.any():
        canonical[moving] = front_blend_s + canonical_times(trial, front, starts, source[moving])
    canonical[perf == 0.0] = 0.0
    return canonical, source
