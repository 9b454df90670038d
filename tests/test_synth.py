"""Tests of the synthetic take generator: BVH, motion, camera, rendering, takes and truth."""
from __future__ import annotations

from pathlib import Path

import cv2
import numpy as np
import pytest

from lampcap.core.lamps import DEFAULT_PALETTE, LAMP_INDEX, LAMPS, VIEWS
from lampcap.core.synth import bvh, camera, motion, render, takes

ROOT = Path(__file__).resolve().parents[1]
CLIP = ROOT / "sample_blend/mocap/13_29_clip.bvh"

TINY_BVH = """HIERARCHY
ROOT Hips
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  JOINT Chest
  {
    OFFSET 0 2 0
    CHANNELS 3 Xrotation Yrotation Zrotation
    End Site
    {
      OFFSET 1 0 0
    }
  }
}
MOTION
Frames: 2
Frame Time: 0.5
1 2 3 0 0 0 0 0 0
1 2 3 90 0 0 90 90 0
"""


@pytest.fixture(scope="module")
def clip():
    return bvh.read_bvh(CLIP)


@pytest.fixture(scope="module")
def perf(clip):
    return motion.motion_from_bvh(clip)


@pytest.fixture(scope="module")
def tpose(clip):
    """The CMU rest pose (arms out, a T-pose) placed in the world."""
    rest = bvh.Bvh(clip.joints, clip.frame_time, np.zeros((1, clip.motion.shape[1])))
    return motion.motion_from_bvh(rest).lamps[0]


@pytest.fixture(scope="module")
def rig():
    return camera.standard_rig(320, 240)


def test_bvh_forward_kinematics_on_hand_written_file():
    b = bvh.parse_bvh(TINY_BVH)
    assert b.names == ("Hips", "Chest", "Chest End")
    assert b.fps == 2.0 and b.frame_count == 2
    positions, _ = bvh.forward_kinematics(b)
    # frame 0: no rotation; frame 1: root Rz(90), chest Rx(90) then Ry(90) in channel order.
    expected = np.array([[[1, 2, 3], [1, 4, 3], [2, 4, 3]],
                         [[1, 2, 3], [-1, 2, 3], [-2, 2, 3]]], float)
    np.testing.assert_allclose(positions, expected, atol=1e-6)


def test_rotation_order_follows_channels():
    x = np.array([1.0, 0.0, 0.0])
    np.testing.assert_allclose(bvh.rotation_matrices([90, 90], "XY") @ x, [0, 1, 0], atol=1e-12)
    np.testing.assert_allclose(bvh.rotation_matrices([90, 90], "YX") @ x, [0, 0, -1], atol=1e-12)


def test_bvh_write_read_round_trip(tmp_path):
    b = bvh.parse_bvh(TINY_BVH)
    bvh.write_bvh(b, tmp_path / "t.bvh")
    again = bvh.read_bvh(tmp_path / "t.bvh")
    assert again.joints == b.joints
    np.testing.assert_allclose(bvh.forward_kinematics(again)[0], bvh.forward_kinematics(b)[0])


def test_tpose_lamp_heights_and_sides(tpose):
    z = dict(zip(LAMPS, tpose[:, 2]))
    assert z["head"] > z["neck"] > z["waist"] > z["knee.R"] > z["ankle.R"]
    assert z["waist"] > z["hip.L"] > z["knee.L"] > z["ankle.L"]
    assert z["waist"] - 0.5 * (z["hip.R"] + z["hip.L"]) == pytest.approx(0.10, abs=1e-6)
    for name in LAMPS:
        if name.endswith(".L"):
            assert tpose[LAMP_INDEX[name], 0] > 0.05
            assert tpose[LAMP_INDEX[name.replace(".L", ".R")], 0] < -0.05
    assert 1.45 < z["head"] < 1.75     # subject 13 at 0.056444 m per unit


def test_motion_is_placed_facing_the_front_camera(perf, rig):
    first = perf.lamps[0]
    hips = 0.5 * (first[LAMP_INDEX["hip.R"]] + first[LAMP_INDEX["hip.L"]])
    np.testing.assert_allclose(hips[:2], 0.0, atol=1e-9)
    across = first[LAMP_INDEX["hip.L"]] - first[LAMP_INDEX["hip.R"]]
    assert abs(across[1]) < 1e-9 and across[0] > 0
    ankles = perf.lamps[:, [LAMP_INDEX["ankle.R"], LAMP_INDEX["ankle.L"]], 2]
    assert ankles.min() == pytest.approx(0.08)
    knees = first[[LAMP_INDEX["knee.R"], LAMP_INDEX["knee.L"]], 1]
    assert (knees < -0.05).all()        # the clip starts crouching: knees forward, toward -Y
    xy, _ = camera.project(rig["front"], first)
    assert xy[LAMP_INDEX["shoulder.R"], 0] < xy[LAMP_INDEX["shoulder.L"], 0] - 20


def test_lamp_positions_interpolate_linearly(perf):
    t = np.array([0.0, 0.5 / perf.fps, 1.0 / perf.fps, -1.0, 99.0])
    out = motion.lamp_positions_at(perf, t)
    np.testing.assert_allclose(out[1], 0.5 * (perf.lamps[0] + perf.lamps[1]))
    np.testing.assert_allclose(out[[0, 2, 3, 4]], perf.lamps[[0, 1, 0, -1]])


def test_projection_of_a_known_point():
    fov = np.degrees(2 * np.arctan(120 / 300))
    cam = camera.Camera((0.0, -3.0, 1.0), (0.0, 1.0, 0.0), fov, 320, 240)
    assert cam.focal_px == pytest.approx(300)
    xy, depth = camera.project(cam, np.array([[0.3, 0.0, 1.5], [0.0, 0.0, 1.0]]))
    np.testing.assert_allclose(xy, [[189.5, 69.5], [159.5, 119.5]])
    np.testing.assert_allclose(depth, [3.0, 3.0])
    ray = camera.pixel_rays(cam, xy[:1])[0]
    np.testing.assert_allclose(ray, np.array([0.3, 3.0, 0.5]) / np.linalg.norm([0.3, 3, 0.5]))
    again = camera.Camera.from_array(cam.to_array())
    assert again == cam
    projected = cam.K @ (cam.R @ np.array([0.3, 0.0, 1.5]) + cam.t)
    np.testing.assert_allclose(projected[:2] / projected[2], xy[0])


def test_standard_rig_looks_at_the_subject(rig, perf):
    assert rig["left"].position[0] > 0 and rig["right"].position[0] < 0
    assert rig["front"].position[1] < 0
    for view, cam in rig.items():
        xy, _ = camera.project(cam, np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 1.70]]))
        assert xy[0, 1] - xy[1, 1] == pytest.approx(0.8 * 240, rel=1e-6), view
        lamps_xy, _ = camera.project(cam, perf.lamps.reshape(-1, 3))
        assert np.isfinite(lamps_xy).all()
        assert (lamps_xy >= 0).all() and (lamps_xy[:, 0] < 320).all()
        assert (lamps_xy[:, 1] < 240).all(), view


def _lamp_blobs(image, truth, threshold=40):
    """Intensity centroid and mean rim hue of each visible lamp, from a 15x15 window."""
    hsv = cv2.cvtColor(image, cv2.COLOR_BGR2HSV_FULL).astype(float)
    out = {}
    for i, name in enumerate(LAMPS):
        x0, y0 = np.round(truth.xy[i]).astype(int) - 7
        win = image[y0:y0 + 15, x0:x0 + 15].astype(float).sum(axis=2)
        w = np.where(win > threshold, win, 0.0)
        ys, xs = np.mgrid[y0:y0 + 15, x0:x0 + 15]
        centroid = np.array([(w * xs).sum(), (w * ys).sum()]) / w.sum()
        pix = hsv[y0:y0 + 15, x0:x0 + 15].reshape(-1, 3)
        rim = pix[(pix[:, 1] > 180) & (pix[:, 2] > 80), 0] * 360 / 256
        hue = np.degrees(np.angle(np.exp(1j * np.radians(rim)).mean())) % 360
        out[name] = centroid, hue
    return out


def test_rendered_lamps_sit_on_their_true_centres_with_their_hues(perf, rig):
    image, truth = render.render_frame(rig["front"], perf.lamps[0],
                                       rng=np.random.default_rng(1))
    assert image.shape == (240, 320, 3) and image.dtype == np.uint8
    assert truth.visible.all()
    for name, (centroid, hue) in _lamp_blobs(image, truth).items():
        assert np.linalg.norm(centroid - truth.xy[LAMP_INDEX[name]]) < 0.2, name
        assert abs((hue - DEFAULT_PALETTE[name] + 180) % 360 - 180) < 5, name
    radius = rig["front"].focal_px * render.RenderStyle().lamp_radius_m / truth.depth
    assert (2.5 < radius).all() and (radius < 4).all()
    background = image[:20, :20].astype(float)
    assert 1 < background.mean() < 6 and 1 < background.std() < 3


def test_a_lamp_behind_the_torso_is_hidden(tpose, rig):
    cam = rig["front"]
    wrist = LAMP_INDEX["wrist.R"]
    style = render.RenderStyle(noise_sigma=0.0)
    seen = {}
    for y in (-0.4, 0.4):                     # in front of the chest, then behind the back
        lamps = tpose.copy()
        lamps[wrist] = (0.0, y, 1.2)
        lamps[LAMP_INDEX["elbow.R"]] = (-0.2, 0.5 * y, 1.25)
        image, truth = render.render_frame(cam, lamps, style=style)
        x, yy = np.round(truth.xy[wrist]).astype(int)
        seen[y] = truth.visible[wrist], int(image[yy - 3:yy + 4, x - 3:x + 4].max())
    assert seen[-0.4][0] and seen[-0.4][1] == 255
    assert not seen[0.4][0] and seen[0.4][1] < 10
    bare = render.RenderStyle(noise_sigma=0.0, body=False)
    image, truth = render.render_frame(cam, lamps, style=bare)
    assert truth.visible.all() and image[yy - 3:yy + 4, x - 3:x + 4].max() == 255


def test_side_views_hide_the_far_side(perf, rig):
    first = perf.lamps[0]
    for view, near, far in (("left", ".L", ".R"), ("right", ".R", ".L")):
        truth = render.lamp_truth(rig[view], first)
        hidden = {n for n, v in zip(LAMPS, truth.visible) if not v}
        assert {"shoulder" + far, "elbow" + far, "knee" + far} <= hidden, view
        assert not hidden & {"head", "neck", "waist", "shoulder" + near, "hip" + near}, view


def test_time_warp_is_monotone_with_a_static_lead_in():
    plan = takes.TakePlan(lead_in_s=1.0, amplitude=0.08, period_s=2.0, phase=0.5, ramp_s=0.3)
    perf_t = takes.performance_times(plan, 20.0, 3.0)
    assert perf_t[-1] == 3.0 and perf_t[-2] < 3.0
    assert np.count_nonzero(perf_t == 0) == 21          # frames 0..20 (t <= 1.0 s)
    steps = np.diff(perf_t)
    assert (steps[20:] > 0).all()
    pace = steps[20 + 6:-1] * 20.0                      # after the 0.3 s ramp
    assert pace.min() > 1 - 0.08 - 1e-3 and pace.max() < 1 + 0.08 + 1e-3
    assert 3.0 / 1.08 < (len(perf_t) - 21) / 20 < 3.0 / 0.92 + 0.3


def test_lead_in_frames_are_static(perf, rig):
    plan = takes.TakePlan(lead_in_s=0.5)
    times = takes.performance_times(plan, 20.0, perf.duration)[:12]
    style = render.RenderStyle(noise_sigma=0.0)
    frames = [render.render_frame(rig["left"], motion.lamp_positions_at(perf, [t])[0],
                                  style=style)[0] for t in times]
    assert all(np.array_equal(frames[0], f) for f in frames[1:11])
    assert not np.array_equal(frames[0], frames[11])


@pytest.mark.parametrize("codec", ["h264", "mjpg"])
def test_takes_written_and_read_back(tmp_path, clip, codec):
    short = motion.motion_from_bvh(clip, 0.0, 0.6)
    plans = {view: takes.TakePlan(lead_in_s=lead) for view, lead in zip(VIEWS, (0.2, 0.3, 0.4))}
    path = takes.make_takes(short, tmp_path, fps=20.0, size=(160, 120), codec=codec,
                            plans=plans, seed=3)
    truth = takes.load_truth(path)
    assert (truth.width, truth.height, truth.fps) == (160, 120, 20.0)
    assert truth.palette == DEFAULT_PALETTE
    for view, vt in truth.views.items():
        n = len(vt.perf_time)
        assert vt.xy.shape == (n, 15, 2) and vt.visible.shape == (n, 15)
        assert vt.visible.dtype == bool
        assert vt.lead_in_frames == round(plans[view].lead_in_s * 20) + 1
        cap = cv2.VideoCapture(str(tmp_path / vt.video))
        assert cap.get(cv2.CAP_PROP_FPS) == pytest.approx(20.0)
        count = 0
        while True:
            ok, frame = cap.read()
            if not ok:
                break
            assert frame.shape == (120, 160, 3)
            count += 1
        assert count == n, view
    assert truth.joints.shape == (len(truth.views["front"].perf_time), 15, 3)
    np.testing.assert_allclose(truth.joints[0], short.lamps[0])
    sync = takes.true_sync(truth, "right")
    assert sync.shape == truth.joints.shape[:1] and (np.diff(sync) >= 0).all()
    front_t, right_t = truth.views["front"].perf_time, truth.views["right"].perf_time[sync]
    moving = front_t > 0
    assert np.abs(front_t[moving] - right_t[moving]).max() <= 0.5 / 20 * 1.1 + 1e-9
    assert sync[truth.views["front"].lead_in_frames] == truth.views["right"].lead_in_frames


def test_sample_truth_matches_its_videos():
    folder = ROOT / "sample_blend/jumping_jacks"
    truth = takes.load_truth(folder / "truth.npz")
    first = truth.views["front"]
    assert first.visible[0].all()
    d = np.linalg.norm(first.xy[0, :, None] - first.xy[0, None], axis=-1) + 99 * np.eye(15)
    assert d.min() > 10                 # no two lamps merge in the first front frame
    for view, vt in truth.views.items():
        cap = cv2.VideoCapture(str(folder / vt.video))
        assert int(cap.get(cv2.CAP_PROP_FRAME_COUNT)) == len(vt.perf_time), view
        assert (folder / vt.video).stat().st_size < 1_000_000
