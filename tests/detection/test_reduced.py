"""Big lamps found at a reduced resolution: the full-resolution detections, to a fraction of a
pixel."""
import cv2
import numpy as np
import pytest

from lampcap.core.detection import reduced
from lampcap.core.detection.detect import detect_stream, stream_scale
from lampcap.core.detection.hue import hue_distance
from lampcap.core.detection.sparse import detect_frames_sparse
from lampcap.core.detection.threshold import frame_threshold
from lampcap.core.settings import Settings
from lampcap.core.synth.render import lamp_size_style, render_frame
from lampcap.core.values import Detection

from rendered_lamps import camera, standing_lamps


@pytest.mark.parametrize("factor", [2, 3])
@pytest.mark.parametrize("radius", [20, 40])
def test_reduced_resolution_gives_the_full_resolution_lamps(radius, factor):
    image, truth = render_frame(camera(1920, 1080), standing_lamps(),
                                style=lamp_size_style(radius, body=False),
                                rng=np.random.default_rng(4))
    threshold = frame_threshold(image)
    full = detect_frames_sparse([image], Settings(), threshold)[0]
    half = detect_frames_sparse([image], Settings(), threshold, scale=factor)[0]
    assert len(half.xy) == len(full.xy) >= 12
    match = np.linalg.norm(full.xy[:, None] - half.xy[None], axis=-1).argmin(axis=1)
    assert sorted(match) == list(range(len(full.xy)))   # the same lamps (in another order)
    np.testing.assert_array_equal(half.split[match], full.split)
    lone = ~full.split
    np.testing.assert_allclose(half.xy[match][lone], full.xy[lone], atol=0.02)
    # Split pieces: plain means of each hue class's coloured pixels, sampled otherwise.
    np.testing.assert_allclose(half.xy[match], full.xy, atol=1.0)
    np.testing.assert_allclose(half.area[match], full.area, rtol=0.1)
    assert hue_distance(half.hue[match], full.hue).max() < 1.0
    def error(xy):   # from the nearest visible lamp's projected centre
        return np.linalg.norm(xy[:, None] - truth.xy[truth.visible][None], axis=-1).min(axis=1)

    assert (error(half.xy[match][lone]) <= error(full.xy[lone]) + 0.02).all()
    if radius == 20:                                   # no lamps merged: sub-pixel
        assert error(half.xy[match][lone]).max() < 0.3


@pytest.mark.parametrize("factor", [2, 3])
def test_reduced_frames_average_blocks_where_sliced(factor):
    frame = np.random.default_rng(0).integers(0, 256, (11, 14, 3), dtype=np.uint8)
    small = reduced.Reduced(frame, factor)
    h, w = 11 // factor, 14 // factor
    assert small.shape == (h, w, 3)
    blocks = frame[:h * factor, :w * factor].reshape(h, factor, w, factor, 3).mean(axis=(1, 3))
    np.testing.assert_allclose(small[1:4, 2:w], blocks[1:4, 2:w], atol=0.5 + 1e-9)
    assert small[2:2, 0:w].shape == (0, w, 3)
    box = np.array([[0, 3, 4, 9, 10]])       # frame, x0, y0, x1, y1: outwards, then MARGIN
    m = reduced.MARGIN
    np.testing.assert_array_equal(
        reduced.reduced_boxes(box, 110, 140, factor),
        [[0, max(0, 3 // factor - m), max(0, 4 // factor - m), -(-9 // factor) + m,
          -(-10 // factor) + m]])


def test_the_scale_follows_the_lamps_median_area_with_hysteresis():
    def det(area):
        return Detection(np.zeros((3, 2)), np.full(3, float(area)), np.zeros(3),
                         np.zeros(3, bool))

    two, three = reduced.REDUCE_AREAS[2], reduced.REDUCE_AREAS[3]
    assert reduced.scale_for([det(100)], 1) == 1
    assert reduced.scale_for([det(two)], 1) == 2 and reduced.scale_for([det(three)], 1) == 3
    assert reduced.scale_for([det(0.6 * two)], 2) == 2       # wavering: kept
    assert reduced.scale_for([det(0.6 * two)], 1) == 1
    assert reduced.scale_for([det(0.6 * three)], 3) == 3
    assert reduced.scale_for([det(0.6 * two)], 3) == 2       # down as far as it must
    assert reduced.scale_for([det(100)], 3) == 1
    assert reduced.scale_for([Detection(np.zeros((0, 2)), np.zeros(0), np.zeros(0),
                                        np.zeros(0, bool))], 2) == 2


def test_a_stream_of_big_lamps_is_detected_at_a_reduced_resolution(monkeypatch):
    frames = [render_frame(camera(1920, 1080), standing_lamps(),
                           style=lamp_size_style(radius, body=False),
                           rng=np.random.default_rng(radius))[0] for radius in (20, 20, 20, 3)]
    scales = []
    sparse_pass = detect_frames_sparse

    def recorded(batch, settings, threshold, scale=1):
        scales.append(scale)
        return sparse_pass(batch, settings, threshold, scale)

    monkeypatch.setattr("lampcap.core.detection.detect.BATCH_PIXELS", 1920 * 1080)
    monkeypatch.setattr("lampcap.core.detection.detect.detect_frames_sparse", recorded)
    dets = list(detect_stream(frames, Settings(min_lamp_area=1.0), frame_threshold(frames[0])))
    assert scales[0] == 1 and set(scales[1:]) <= {2, 3} and len(dets) == 4
    assert all(len(d.xy) >= 12 for d in dets[:3])


def test_a_stream_starts_at_the_scale_its_earlier_frames_call_for(monkeypatch):
    style = lamp_size_style(20, body=False)
    frames = [render_frame(camera(1920, 1080), standing_lamps(), style=style,
                           rng=np.random.default_rng(k))[0] for k in range(2)]
    threshold, settings = frame_threshold(frames[0]), Settings(min_lamp_area=1.0)
    first = list(detect_stream(frames[:1], settings, threshold))
    assert stream_scale(first, 1080, 1920) == reduced.scale_for(first, 1) > 1
    scales = []
    sparse_pass = detect_frames_sparse

    def recorded(batch, settings, threshold, scale=1):
        scales.append(scale)
        return sparse_pass(batch, settings, threshold, scale)

    monkeypatch.setattr("lampcap.core.detection.detect.detect_frames_sparse", recorded)
    later = list(detect_stream(frames[1:], settings, threshold, stream_scale(first, 1080, 1920)))
    assert scales == [stream_scale(first, 1080, 1920)] and len(later[0].xy) >= 12


def test_a_light_below_min_area_stays_out_at_a_reduced_resolution():
    """Six big lamps and six small lights under min_area (a 6 px radius: 113 px against 162 at
    1080p): reduced by 3, each small light gains a rim of partly covered blocks, which once let
    some of them through; held to min_area at full resolution, only the lamps are found."""
    frame = np.zeros((1080, 1920, 3), np.uint8)
    colours = [(0, 0, 255), (0, 255, 0), (255, 0, 0), (0, 255, 255), (255, 0, 255), (255, 255, 0)]
    for k, colour in enumerate(colours):
        cv2.circle(frame, (200 + 260 * k, 300), 30, colour, -1, cv2.LINE_AA)
        cv2.circle(frame, (230 + 260 * k, 700), 6, colour, -1, cv2.LINE_AA)
    settings = Settings()
    assert 6 ** 2 * np.pi < settings.min_area(1080)
    threshold = frame_threshold(frame)
    full = detect_frames_sparse([frame], settings, threshold)[0]
    for factor in (2, 3):
        found = detect_frames_sparse([frame], settings, threshold, scale=factor)[0]
        assert len(found.xy) == len(full.xy) == 6, factor
        assert (found.xy[:, 1] < 400).all()
