"""A small subset of the hard set (issue 13), as CI can render it: three captures of the mocap
clips in sample_blend/mocap through core.synth.footage_takes with the hard recipe (lamps at
joint centres hidden by any body part, cameras pitched, rolled and off 90 degrees, the performer
turned and moved between takes, lamps of uneven brightness and hue, a dim room, motion blur,
H.264 at phone bitrates, white balance per take), 320x240 at 20 frames/s. Each is captured as
the batch script does and scored against its truth: identity and swaps per view, and the
bone-direction error. The bounds are today's figures with a margin (tools/bench_real_takes.py
measures the whole set): a regression fails here, an improvement tightens them."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from lampcap.core import metrics
from lampcap.core.lamps import VIEWS
from lampcap.core.pipeline import capture
from lampcap.core.settings import Settings
from lampcap.core.synth import bvh, footage, footage_takes, takes

MOCAP = Path(__file__).resolve().parents[1] / "sample_blend" / "mocap"
#: Identity tolerance at 240 rows, as the benchmarks'.
RADIUS_PX = 2.0

#: name: (clip, section, recipe, seed, {view: (least identity %, most swaps)},
#: (most bone median, most bone p95) degrees). Measured figures in the comments.
CASES = {
    "jacks_single_calib": (
        "13_29_clip.bvh", footage_takes.Section(0.0, 4.2),
        footage.Footage(performances="single", first_pose="calibration"), 31,
        {"front": (94.0, 2), "left": (85.0, 16), "right": (89.0, 8)},    # 95.1/0, 88.7/12, 91.3/5
        (2.6, 28.0)),                                                   # 1.85 / 25.3
    "twist_single_natural": (
        "13_29_twist_clip.bvh", footage_takes.Section(0.0, 3.5),
        footage.Footage(performances="single", first_pose="natural"), 34,
        {"front": (98.0, 2), "left": (98.0, 2), "right": (94.0, 4)},     # 99.6/0, 100/0, 96.5/2
        (3.6, 26.0)),                                                   # 2.96 / 22.3
    "jacks_different_calib": (
        "13_29_clip.bvh", footage_takes.Section(0.0, 4.2),
        footage.Footage(performances="different", first_pose="calibration", cycles=2), 35,
        {"front": (94.0, 2), "left": (87.0, 4), "right": (87.0, 8)},     # 96.8/0, 90.8/1, 90.2/4
        (4.7, 26.0)),                                                   # 4.10 / 20.9
}


@pytest.fixture(scope="module", params=sorted(CASES))
def hard(request, tmp_path_factory):
    """(name, truth, capture) of one case, rendered and captured once."""
    clip, section, recipe, seed, _, _ = CASES[request.param]
    folder = tmp_path_factory.mktemp(request.param)
    path = footage_takes.make_footage_takes(bvh.read_bvh(MOCAP / clip), section, folder, recipe,
                                            size=(320, 240), fps=20.0, seed=seed,
                                            source=f"test {clip}")
    truth = takes.load_truth(path)
    with np.load(path) as z:
        height = round(float(z["subject_height_m"]), 2)
    paths = [str(folder / truth.views[v].video) for v in VIEWS]
    return request.param, truth, capture(*paths, Settings(subject_height=height))


def test_identity_per_view_on_hard_takes(hard):
    name, truth, result = hard
    for view, (least, most_swaps) in CASES[name][4].items():
        track, vt = result.tracks[view], truth.views[view]
        n = min(len(track.xy), len(vt.xy))
        scores = metrics.track_scores(track.xy[:n], track.state[:n], vt.xy[:n], vt.visible[:n],
                                      RADIUS_PX)
        assert 100.0 * scores.identity_accuracy >= least, (name, view, scores)
        assert scores.swaps <= most_swaps, (name, view, scores)


def test_bone_directions_on_hard_takes(hard):
    name, truth, result = hard
    errors = metrics.bone_direction_errors(result.joints, truth.joints)
    median, p95 = CASES[name][5]
    assert np.median(errors) <= median and np.percentile(errors, 95) <= p95, (
        name, np.median(errors), np.percentile(errors, 95))
