"""Synchronisation (paper 3.10): time warps, and in front of or behind the body."""
from pathlib import Path

import numpy as np
import pytest

from lampcap.core.lamps import LAMP_INDEX, SEGMENT_INDEX, SEGMENTS
from lampcap.core.reconstruct import sync
from lampcap.core.reconstruct.signs import forward_signs
from lampcap.core.synth import bvh, camera, motion


def test_time_warp_recovers_a_known_warp():
    """A side take with a 12-frame lead-in and 8% slower: the warp finds it within a frame."""
    t_front = np.arange(120) / 20.0
    signal = lambda t: np.stack([np.sin(2.1 * t), np.cos(1.3 * t + 0.5), np.sin(3.7 * t) * 0.5], -1)
    lead = 12
    side_time = np.concatenate([np.zeros(lead), np.arange(150) / 20.0 / 1.08])
    cost = sync.frame_costs(signal(t_front), signal(side_time))
    path = sync.time_warp(cost)
    truth = lead + np.round(t_front * 20.0 * 1.08).astype(int)
    inside = truth < len(side_time)
    assert np.abs(path[inside][1:] - truth[inside][1:]).max() <= 1
    assert (np.diff(path) >= 0).all()


def test_forward_signs_from_the_side_take():
    """A forearm swings forward, back through the plane, behind, and forward again."""
    frames = 80
    t = np.arange(frames)
    depth = 50 * np.sin(2 * np.pi * t / 40.0)       # + in front of the body (side take truth)
    fb = np.rad2deg(np.arcsin(np.abs(depth) / 60.0))
    forearm = SEGMENT_INDEX["forearm.R"]
    fb_all = np.zeros((frames, len(SEGMENTS)))
    fb_all[:, forearm] = fb
    offsets = np.full((frames + 10, len(SEGMENTS)), np.nan)
    offsets[10:, forearm] = depth          # the side take starts 10 frames earlier
    maps = {"right": t + 10, "left": t + 10}
    signs = forward_signs(fb_all, {"right": offsets, "left": offsets}, maps)[:, forearm]
    far = np.abs(depth) > 5
    assert (signs[far] == np.sign(depth[far])).all()


def test_long_takes_are_warped_coarse_to_fine_with_the_same_result():
    """Past FULL_WARP_PAIRS the warp is searched in a band around a coarse one: same path."""
    rng = np.random.default_rng(3)
    signal = lambda t: np.stack([np.sin(2.1 * t), np.cos(1.3 * t + 0.5), np.sin(3.7 * t) * 0.5], -1)
    t_front = np.arange(400) / 20.0
    side_time = np.concatenate([np.zeros(25), np.arange(460) / 20.0 / 1.07])
    front = signal(t_front) + rng.normal(0, 0.02, (400, 3))
    side = signal(side_time) + rng.normal(0, 0.02, (485, 3))
    full = sync.time_warp(sync.frame_costs(front, side))
    banded = sync.warp(front, side, full_pairs=10_000)       # 400 x 485 pairs: banded

    assert np.abs(banded - full).max() <= 1
    assert (np.diff(banded) >= 0).all() and (np.diff(banded) <= 2).all()


def test_a_constant_difference_between_views_does_not_shift_the_warp():
    """Side features offset by a constant per feature (another camera height), and a start that
    eases in slowly after a 12-frame lead-in: the registered warp finds every moving frame
    within a frame; the plain warp slips by several."""
    ease = lambda t: np.where(t > 0, t - np.sin(np.clip(t, 0, 2)) * 0.5, 0.0)   # slow start
    signal = lambda t: np.stack([np.sin(1.1 * ease(t)), np.cos(0.9 * ease(t) + 0.5),
                                 0.5 * np.sin(1.7 * ease(t))], -1)
    front_time = np.concatenate([np.zeros(20), np.arange(120) / 20.0])
    side_time = np.concatenate([np.zeros(12), np.arange(140) / 20.0 / 1.06])
    front = signal(front_time)
    side = signal(side_time) + np.array([0.12, -0.1, 0.08])
    truth = 12 + np.round(np.clip(np.arange(140) - 20, 0, None) * 1.06).astype(int)
    moving = (front_time > 0) & (truth < len(side_time))
    path, shifted = sync.registered_warp(front, side)
    assert np.abs(path - truth)[moving].max() <= 1
    assert np.abs(shifted - signal(side_time)).max() < 0.05     # most of the offset is gone
    assert np.abs(sync.warp(front, side) - truth)[moving].max() >= 3


# --- whole takes: jumping jacks from the committed CMU clip, seen by the front and right cameras

CLIP = Path(__file__).resolve().parents[2] / "sample_blend/mocap/13_29_clip.bvh"
FPS, FRONT_LEAD = 20.0, 20


@pytest.fixture(scope="module")
def jacks():
    return motion.motion_from_bvh(bvh.read_bvh(CLIP))


def _takes(jacks, side_lead: int, pace: float):
    """Front and right takes' lamp pixels of the same jumping jacks, the side take `pace` times
    as long after a lead-in of side_lead frames; and the true side frame of each front frame."""
    rig = camera.standard_rig(320, 240)
    moving = np.arange(int(jacks.duration * FPS)) / FPS
    front_t = np.concatenate([np.zeros(FRONT_LEAD), moving])
    side_t = np.concatenate([np.zeros(side_lead), np.arange(int(len(moving) * pace)) / FPS / pace])
    front = camera.project(rig["front"], motion.lamp_positions_at(jacks, front_t))[0]
    side = camera.project(rig["right"], motion.lamp_positions_at(jacks, side_t))[0]
    truth = side_lead + np.round((np.arange(len(front_t)) - FRONT_LEAD) * pace).astype(int)
    return front, side, truth


def _errors(front, side, truth):
    """Sync error (frames) of the moving front frames the side take also shows."""
    path, _ = sync.sync_map(front, side, "right")
    known = (np.arange(len(truth)) >= FRONT_LEAD) & (truth < len(side))
    return np.abs(path - truth)[known]


def test_a_side_take_that_hides_its_ankles_at_the_start_syncs_within_a_frame(jacks):
    """The right take's ankles unseen for its first 50 frames (lead-in and first jacks), 12
    frames more lead-in and 10% slower: heights are scaled from the whole take, not frame 0
    (where NaN ankles made every feature unknown and the warp a diagonal: 16 frames off)."""
    front, side, truth = _takes(jacks, side_lead=32, pace=1.1)
    side[:50, [LAMP_INDEX["ankle.R"], LAMP_INDEX["ankle.L"]]] = np.nan
    errors = _errors(front, side, truth)
    assert np.median(errors) <= 1 and errors.max() <= 2


def test_a_side_take_that_never_shows_its_ankles_syncs_from_its_knees(jacks):
    """No ankle in the whole right take: its scale comes from the knees (scale_lamps)."""
    front, side, truth = _takes(jacks, side_lead=12, pace=0.95)
    side[:, [LAMP_INDEX["ankle.R"], LAMP_INDEX["ankle.L"]]] = np.nan
    assert sync.scale_lamps(front, side) == ("knee.R", "knee.L")
    errors = _errors(front, side, truth)
    assert np.median(errors) <= 1 and errors.max() <= 2


# --- a performer walking across the room: each take's scale changes as it goes

WALK = Path(__file__).resolve().parents[2] / "sample_blend/mocap/131_01_walk_clip.bvh"
#: Half a window of local scale (frames) and the image's centre row, 320x240.
LOCAL = ((119.5, 20), (119.5, 20))


def _walked_takes(clip, view: str, walk: np.ndarray, side_lead: int = 12, pace: float = 1.05):
    """Front and `view` takes of a clip whose performer walks by `walk` (metres, X Y Z) over
    the motion, the side take `pace` times as long after side_lead frames; the true map."""
    rig = camera.standard_rig(320, 240)
    moving = np.arange(int(clip.duration * FPS)) / FPS
    front_t = np.concatenate([np.zeros(FRONT_LEAD), moving])
    side_t = np.concatenate([np.zeros(side_lead), np.arange(int(len(moving) * pace)) / FPS / pace])

    def lamps(t):
        return motion.lamp_positions_at(clip, t) + (t / clip.duration)[:, None, None] * walk

    front = camera.project(rig["front"], lamps(front_t))[0]
    side = camera.project(rig[view], lamps(side_t))[0]
    truth = side_lead + np.round((np.arange(len(front_t)) - FRONT_LEAD) * pace).astype(int)
    return front, side, truth


def test_a_walk_towards_a_side_camera_syncs_at_each_frames_scale():
    """The performer walks 1.5 m towards the right camera and 0.75 m away from the front one
    (the right take's image doubles, the front's shrinks): matched at one scale per take,
    the walk reads as the body rising and sinking, 4 frames off; at each frame's scale
    (local_scale), 2 at most and mostly within a frame."""
    walk = motion.motion_from_bvh(bvh.read_bvh(WALK))
    front, side, truth = _walked_takes(walk, "right", np.array([-1.5, 0.75, 0.0]))
    known = (np.arange(len(truth)) >= FRONT_LEAD) & (truth < len(side))
    assert sync.local_scale(side, sync.SCALE_LAMPS[0], 20)[-1] > 1.3 * sync.local_scale(
        side, sync.SCALE_LAMPS[0], 20)[FRONT_LEAD]
    one, _ = sync.sync_map(front, side, "right")
    each, _ = sync.sync_map(front, side, "right", LOCAL)
    assert np.abs(one - truth)[known].max() >= 4
    assert np.abs(each - truth)[known].max() <= 2 and np.mean(np.abs(each - truth)[known]) < 1


def test_a_performer_in_place_syncs_as_with_one_scale(jacks):
    """Jumping jacks in place: the takes' scales do not change (LOCAL_SCALE_RANGE), and the map
    with local scales given is the map with one scale per take."""
    front, side, truth = _takes(jacks, side_lead=32, pace=1.1)
    assert np.array_equal(sync.sync_map(front, side, "right", LOCAL)[0],
                          sync.sync_map(front, side, "right")[0])
