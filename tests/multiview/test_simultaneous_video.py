"""The simultaneous mode end to end: three cameras' H.264 takes of one performance, rendered
by core.synth.simultaneous, through detection, tracking, sync, self-calibration and
triangulation (core.pipeline.capture)."""
from pathlib import Path

import numpy as np
import pytest
from simultaneous_rig import rigid_error_cm

from lampcap.core.pipeline import capture
from lampcap.core.reconstruct.perspective import HEAD_TO_ANKLE_FRACTION
from lampcap.core.settings import Settings
from lampcap.core.synth import bvh, footage, footage_takes, simultaneous

CLIP = Path(__file__).resolve().parents[2] / "sample_blend" / "mocap" / "13_29_clip.bvh"


@pytest.fixture(scope="module")
def takes(tmp_path_factory):
    """2.5 s of jumping jacks filmed at once by three cameras placed by hand at 320x240."""
    folder = tmp_path_factory.mktemp("simultaneous")
    simultaneous.make_simultaneous_takes(
        bvh.read_bvh(CLIP), footage_takes.Section(0.1, 2.6), folder, footage.Footage(),
        simultaneous.Simultaneous(offset_s=(0.3, 0.6)), size=(320, 240), seed=7)
    return folder, dict(np.load(folder / "truth.npz"))


def test_three_cameras_filmed_at_once_are_synced_calibrated_and_triangulated(takes):
    """Sync to 0.1 frame (measured 0.025 / 0.002), reprojection RMS under 1 px (0.46-0.61),
    joints to 4 cm median after one rigid alignment (2.9), scale from the given height."""
    folder, truth = takes
    first = truth["joints_front"][0]
    height = (first[0, 2] - first[[13, 14], 2].mean()) / HEAD_TO_ANKLE_FRACTION
    result = capture(str(folder / "front.mp4"), str(folder / "left.mp4"),
                     str(folder / "right.mp4"), Settings(mode="simultaneous",
                                                         subject_height=height))
    for view in ("left", "right"):
        true = truth[f"side_frame_{view}"]
        solved = np.asarray(result.report["sync_side_frames"][view])
        filmed = (true >= 0) & (true <= len(truth[f"joints_{view}"]) - 1)
        assert np.abs(solved - true)[filmed].mean() < 0.1, view
    assert max(c["reprojection_rms_px"] for c in result.report["cameras"].values()) < 1.0
    ref = truth["joints_front"][:len(result.joints)]
    assert np.median(rigid_error_cm(result.joints, ref)) < 4.0
