"""Three synthetic takes of one performance, written as videos with their ground truth.

Each take is a separate performance of the same motion, as in the paper (3.2, 3.10): the
performer stands still holding the first pose for a lead-in, eases into motion, and then plays the
motion at a gently varying pace. A take's frame k is at take time k / fps; its plan maps take time
to performance time (seconds of the :class:`~.motion.Motion`):

    u = t - lead_in_s,  perf(t) = integral over [0, u] of ramp(s) * (1 + a * sin(2 pi s / P + phi)),

with ramp rising smoothly from 0 to 1 over ``ramp_s`` (so motion starts without a jolt) and
perf = 0 during the lead-in. The take ends at the frame that reaches the end of the performance.

The truth file (``truth.npz``, arrays only, loads without pickle) holds, with v in
front/left/right:

=====================  =================  ==================================================
key                    shape              meaning
=====================  =================  ==================================================
fps                    ()                 frames per second of every take
image_size             (2,) int           width, height
lamps                  (15,) str          lamp names (order of every lamp axis)
palette                (15,)              lamp hues, degrees
views                  (3,) str           "front", "left", "right"
source                 () str             where the motion came from (free text)
joints                 (F_front, 15, 3)   world lamp positions per front frame, metres
camera_v               (12,)              Camera.to_array(): position, look, up, fov_y, w, h
K_v, R_v, t_v          (3,3) (3,3) (3,)   OpenCV intrinsics and world-to-camera pose
video_v                ()  str            the take's file name
plan_v                 (5,)               lead_in_s, amplitude, period_s, phase, ramp_s
lead_in_frames_v       () int             frames before the motion starts (perf_time == 0)
perf_time_v            (F_v,)             performance time of each frame, seconds
xy_v                   (F_v, 15, 2)       true projected lamp centres, pixels
depth_v                (F_v, 15)          depth along the camera axis, metres
visible_v              (F_v, 15) bool     centre in frame and not hidden by the body
=====================  =================  ==================================================
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ..lamps import DEFAULT_PALETTE, LAMPS, VIEWS
from .camera import Camera, standard_rig
from .encode import EXTENSIONS, VideoWriter
from .motion import Motion, lamp_positions_at
from .render import RenderStyle, render_frame


@dataclass(frozen=True)
class TakePlan:
    """How one take performs the motion (see the module docstring for the warp).

    Attributes
    ----------
    lead_in_s:
        Seconds of standing still in the first pose before moving.
    amplitude:
        Relative speed variation a (0.07: the pace varies within +-7%).
    period_s:
        Period P of the speed variation.
    phase:
        Phase phi of the speed variation, radians.
    ramp_s:
        Seconds over which the performer eases from still to full pace.
    """

    lead_in_s: float = 1.0
    amplitude: float = 0.07
    period_s: float = 2.0
    phase: float = 0.0
    ramp_s: float = 0.3

    def to_array(self) -> np.ndarray:
        """(5,) [lead_in_s, amplitude, period_s, phase, ramp_s]."""
        return np.array([self.lead_in_s, self.amplitude, self.period_s, self.phase, self.ramp_s])


def random_plan(rng: np.random.Generator) -> TakePlan:
    """A plausible take: 0.5-1.5 s lead-in, pace varying by 5-10% over 1.5-3 s."""
    return TakePlan(lead_in_s=float(rng.uniform(0.5, 1.5)), amplitude=float(rng.uniform(0.05, 0.1)),
                    period_s=float(rng.uniform(1.5, 3.0)), phase=float(rng.uniform(0, 2 * np.pi)))


def performance_times(plan: TakePlan, fps: float, duration_s: float) -> np.ndarray:
    """Performance time of every frame of a take.

    Parameters
    ----------
    plan:
        The take's lead-in and warp.
    fps:
        The take's frame rate.
    duration_s:
        Length of the performance; the take's last frame is the first to reach it.

    Returns
    -------
    numpy.ndarray
        (F,) non-decreasing performance times: 0 during the lead-in, strictly increasing after.
    """
    steps = 16                                          # integration steps per frame
    slowest = (1.0 - plan.amplitude)
    n_frames = int(np.ceil((plan.lead_in_s + plan.ramp_s + duration_s / slowest) * fps)) + 2
    t = np.arange(n_frames * steps) / (fps * steps)
    u = np.maximum(t - plan.lead_in_s, 0.0)
    ramp = np.clip(u / plan.ramp_s, 0.0, 1.0) if plan.ramp_s > 0 else np.ones_like(u)
    speed = ramp * ramp * (3.0 - 2.0 * ramp) * (
        1.0 + plan.amplitude * np.sin(2 * np.pi * u / plan.period_s + plan.phase))
    perf = np.concatenate([[0.0], np.cumsum(0.5 * (speed[1:] + speed[:-1]) * np.diff(t))])
    perf = np.minimum(perf[::steps], duration_s)
    last = int(np.argmax(perf >= duration_s))
    return perf[:last + 1]


def make_takes(motion: Motion, out_dir: str | Path, *, fps: float = 20.0,
               size: tuple[int, int] = (320, 240), codec: str = "h264", crf: int = 23,
               plans: dict[str, TakePlan] | None = None, seed: int = 0,
               cameras: dict[str, Camera] | None = None, palette: dict[str, float] | None = None,
               style: RenderStyle = RenderStyle(), source: str = "") -> Path:
    """Render the front, left and right takes of `motion` and write their ground truth.

    Parameters
    ----------
    motion:
        The performance.
    out_dir:
        Folder for ``front``, ``left``, ``right`` (.mp4 or .avi) and ``truth.npz``; created.
    fps:
        Frame rate of every take.
    size:
        (width, height) of every take.
    codec:
        ``"h264"`` (.mp4) or ``"mjpg"`` (.avi).
    crf:
        x264 quality for h264 (see :class:`~.encode.VideoWriter`).
    plans:
        TakePlan per view; missing views get :func:`random_plan` from `seed`.
    seed:
        Seeds the plans and the sensor noise.
    cameras:
        Camera per view; default :func:`~.camera.standard_rig` for `size`.
    palette:
        Lamp hues in degrees; default ``DEFAULT_PALETTE``.
    style:
        Look of the frames.
    source:
        Free text stored with the truth (where the motion came from).

    Returns
    -------
    pathlib.Path
        The truth file.
    """
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    rng = np.random.default_rng(seed)
    plans = {view: (plans or {}).get(view) or random_plan(rng) for view in VIEWS}
    cameras = cameras or standard_rig(*size)
    palette = dict(DEFAULT_PALETTE if palette is None else palette)
    truth: dict[str, np.ndarray] = {
        "fps": np.float64(fps), "image_size": np.array(size), "lamps": np.array(LAMPS),
        "palette": np.array([palette[name] for name in LAMPS], float), "views": np.array(VIEWS),
        "source": np.array(source),
    }
    for view in VIEWS:
        perf = performance_times(plans[view], fps, motion.duration)
        video = view + EXTENSIONS[codec]
        xy, depth, visible = _write_take(out_dir / video, cameras[view], motion, perf, fps, size,
                                         codec, crf, palette, style, rng)
        cam = cameras[view]
        truth.update({
            f"camera_{view}": cam.to_array(), f"K_{view}": cam.K, f"R_{view}": cam.R,
            f"t_{view}": cam.t, f"video_{view}": np.array(video),
            f"plan_{view}": plans[view].to_array(),
            f"lead_in_frames_{view}": np.int64(np.count_nonzero(perf == 0.0)),
            f"perf_time_{view}": perf, f"xy_{view}": xy, f"depth_{view}": depth,
            f"visible_{view}": visible,
        })
        if view == "front":
            truth["joints"] = lamp_positions_at(motion, perf)
    path = out_dir / "truth.npz"
    np.savez_compressed(path, **truth)
    return path


def _write_take(path: Path, camera: Camera, motion: Motion, perf: np.ndarray, fps: float,
                size: tuple[int, int], codec: str, crf: int, palette: dict[str, float],
                style: RenderStyle, rng: np.random.Generator):
    n = len(perf)
    xy, depth = np.empty((n, len(LAMPS), 2)), np.empty((n, len(LAMPS)))
    visible = np.empty((n, len(LAMPS)), bool)
    with VideoWriter(path, fps, size, codec, crf) as writer:
        for k, time_s in enumerate(perf):
            lamps = lamp_positions_at(motion, np.array([time_s]))[0]
            image, frame_truth = render_frame(camera, lamps, palette, style, rng)
            writer.write(image)
            xy[k], depth[k], visible[k] = frame_truth.xy, frame_truth.depth, frame_truth.visible
    return xy, depth, visible


@dataclass(frozen=True)
class ViewTruth:
    """Ground truth of one take (see the table in the module docstring)."""

    camera: Camera
    video: str
    plan: TakePlan
    lead_in_frames: int
    perf_time: np.ndarray   # (F_v,)
    xy: np.ndarray          # (F_v, 15, 2)
    depth: np.ndarray       # (F_v, 15)
    visible: np.ndarray     # (F_v, 15) bool


@dataclass(frozen=True)
class Truth:
    """Ground truth of a synthetic sample, as loaded by :func:`load_truth`."""

    fps: float
    width: int
    height: int
    palette: dict[str, float]
    views: dict[str, ViewTruth]
    joints: np.ndarray      # (F_front, 15, 3) world metres
    source: str = ""


def load_truth(path: str | Path) -> Truth:
    """Read a ``truth.npz`` written by :func:`make_takes`."""
    with np.load(path, allow_pickle=False) as z:
        views = {
            view: ViewTruth(Camera.from_array(z[f"camera_{view}"]), str(z[f"video_{view}"]),
                            TakePlan(*(float(v) for v in z[f"plan_{view}"])),
                            int(z[f"lead_in_frames_{view}"]), z[f"perf_time_{view}"],
                            z[f"xy_{view}"], z[f"depth_{view}"], z[f"visible_{view}"])
            for view in (str(v) for v in z["views"])}
        width, height = (int(v) for v in z["image_size"])
        palette = dict(zip((str(n) for n in z["lamps"]), (float(h) for h in z["palette"])))
        return Truth(float(z["fps"]), width, height, palette, views, z["joints"],
                     str(z["source"]))


def true_sync(truth: Truth, view: str) -> np.ndarray:
    """For each front frame, the frame of take `view` showing the nearest performance time.

    During both lead-ins (performance time 0 in both takes) frames are matched counting back
    from the start of the motion, clamped to the side take's first frame.

    Returns
    -------
    numpy.ndarray
        (F_front,) int frame indices into take `view`.
    """
    front, side = truth.views["front"], truth.views[view]
    j = np.clip(np.searchsorted(side.perf_time, front.perf_time), 1, len(side.perf_time) - 1)
    before, after = side.perf_time[j - 1], side.perf_time[j]
    nearest = np.where(front.perf_time - before <= after - front.perf_time, j - 1, j)
    k = np.arange(len(front.perf_time))
    lead = np.clip(side.lead_in_frames - front.lead_in_frames + k, 0, side.lead_in_frames - 1)
    return np.where(k < front.lead_in_frames, lead, nearest).astype(int)
