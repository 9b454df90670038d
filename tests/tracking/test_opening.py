"""Identification over a take's opening, on rendered takes with known truth: a take that fades in
from black, and hints from the opening's own identifications."""
import numpy as np
import pytest

from lampcap.core import metrics
from lampcap.core.detection.threshold import frame_threshold
from lampcap.core.files.video import iter_frames, read_info
from lampcap.core.lamps import LAMPS
from lampcap.core.settings import Settings
from lampcap.core.synth import camera, encode, motion, render
from lampcap.core.tracking.colours import steady_hues
from lampcap.core.tracking.identify import calibrated_hues
from lampcap.core.tracking.opening import read_opening, steady_hints, steady_threshold
from lampcap.core.tracking.views import track_take
from lampcap.core.values import Detection
from tests.small_takes import _performance

FRAMES, FADE = 30, 12


@pytest.fixture(scope="module")
def fading_take(tmp_path_factory):
    """A front take whose first FADE frames fade in from black, and its truth (xy, visible)."""
    path = tmp_path_factory.mktemp("fade") / "front.mp4"
    performance = _performance()
    cam = camera.standard_rig(320, 240)["front"]
    rng = np.random.default_rng(3)
    style = render.RenderStyle(body_level=8.0)
    xy, visible = [], []
    with encode.VideoWriter(path, 20.0, (320, 240), "h264") as writer:
        for k in range(FRAMES):
            lamps = motion.lamp_positions_at(performance, np.array([k / 20.0]))[0]
            image, truth = render.render_frame(cam, lamps, style=style, rng=rng)
            fade = min(1.0, (k + 1) / FADE)
            writer.write(np.clip(image * fade + 0.5, 0, 255).astype(np.uint8))
            xy.append(truth.xy)
            visible.append(truth.visible)
    return str(path), np.array(xy), np.array(visible)


def test_a_take_fading_in_is_detected_at_its_lit_threshold(fading_take):
    path, true_xy, visible = fading_take
    info = read_info(path)
    frames = list(iter_frames(path, FRAMES))
    lit = [frame_threshold(f) for f in frames]
    opening = read_opening(info, "front", Settings())
    # The take's threshold is the lit frames', not the first faint frame's (a third of it).
    assert lit[0] < 0.6 * lit[-1]
    assert abs(opening.threshold - lit[-1]) <= 1
    track, threshold = track_take(info, "front", Settings())
    scores = metrics.track_scores(track.xy, track.state, true_xy, visible, 2.0)
    assert threshold == opening.threshold
    assert scores.identity_accuracy >= 0.99 and scores.swaps == 0
    assert scores.recall >= 0.95


def test_steady_threshold_keeps_a_steady_take_and_moves_past_a_fade():
    assert steady_threshold(21, [21, 22, 21]) == 21
    assert steady_threshold(21, [23, 23]) == 21            # within FADE_LEVELS: kept
    assert steady_threshold(5, [12, 18, 19, 19]) == 18     # fading in: the median past it
    assert steady_threshold(5, []) == 5


def detection(xy, hue):
    xy = np.asarray(xy, float).reshape(-1, 2)
    return Detection(xy=xy, area=np.full(len(xy), 20.0), hue=np.asarray(hue, float),
                     split=np.zeros(len(xy), bool))


def test_a_hint_one_frame_alone_gives_is_dropped():
    """Three frames: the shoulder is identified on a steady candidate in frames 0 and 1, and on
    a scrap 12 px away in frame 2 alone."""
    s = LAMPS.index("shoulder.R")
    dets = [detection([[100, 50], [130, 80]], [90, 0]),
            detection([[101, 50], [130, 80]], [90, 0]),
            detection([[113, 50], [130, 80]], [90, 0])]
    per_frame = [np.full(len(LAMPS), -1) for _ in dets]
    for chosen in per_frame:
        chosen[s] = 0
    per_frame[1][0] = 1                                   # the head only in frame 1
    hints = steady_hints(per_frame + [None], dets + [detection([], [])], tolerance=3.0)
    assert hints[0][s] == 0 and hints[1][s] == 0
    assert hints[2][s] == -1                              # 12 px from frame 1's: no hint
    assert hints[1][0] == -1                              # no neighbour agrees
    assert hints[3] is None


def test_a_lamps_hue_is_calibrated_over_the_opening_not_one_frame():
    """Five frames: the ankle (palette 270) shows hue 268-272 in four, and in the opening's
    frame is called on a light of hue 307 (the far knee's, its own lost in its glow on the
    floor); the head (palette 0) shows 356 to 2, across 0; the knee is identified in
    no frame and keeps the palette's hue."""
    ankle, head, knee = LAMPS.index("ankle.L"), LAMPS.index("head"), LAMPS.index("knee.R")
    ankle_hues, head_hues = [268, 270, 307, 272, 269], [356, 2, 357, 1, 358]
    dets = [detection([[100, 20], [100, 200]], [h, a]) for h, a in zip(head_hues, ankle_hues)]
    chosen = np.full(len(LAMPS), -1)
    chosen[[head, ankle]] = 0, 1
    hints = tuple(chosen.copy() for _ in dets)
    start = calibrated_hues(dets[2], chosen, Settings().palette)
    hues = steady_hues(start, dets, hints, chosen)
    assert hues[ankle] == 270.0                                       # not 307
    assert hues[head] == 358.0                       # the median of 356..2 across 0, not 180
    assert hues[knee] == Settings().palette["knee.R"]
