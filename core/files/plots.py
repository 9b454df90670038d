"""The paper's figures for a capture, drawn as PNG files with OpenCV (no plotting library).

Fig. 4: the front take's intensity histogram with its curvature and the threshold T.
Fig. 6: the hue histogram of a blob split in two, with the Otsu threshold.
Fig. 10: a side take's forward-back curve of the wrist (relative to the elbow's axis joint).
Fig. 11: the front take's upper-arm length over time against its base length.
Fig. 12: both on the front's timeline through the time warp, with the crossings marked.
"""
from __future__ import annotations

import errno
import os
from collections.abc import Sequence

import cv2
import numpy as np

from ..detection.hue import hsv, otsu_hue_classes
from ..detection.threshold import (binarise, curvature_threshold, histogram_curvature, intensity,
                                   intensity_histogram)
from ..lamps import LAMP_INDEX, SEGMENTS
from ..settings import Settings
from ..reconstruct.signs import crossings
from ..reconstruct.sync import forward_offsets
from ..values import Capture
from .video import iter_frames

SIZE = (640, 360)
MARGIN = 50
COLOURS = [(200, 120, 40), (40, 140, 230), (60, 170, 60), (40, 40, 200)]


def line_chart(series: Sequence[tuple[np.ndarray, np.ndarray, str]], title: str, xlabel: str,
               ylabel: str, vlines: Sequence[tuple[float, str]] = ()) -> np.ndarray:
    """A white BGR image with each (x, y, label) series drawn as a line, plus labelled verticals."""
    width, height = SIZE
    image = np.full((height, width, 3), 255, np.uint8)
    xs = np.concatenate([np.asarray(s[0], float) for s in series])
    ys = np.concatenate([np.asarray(s[1], float) for s in series])
    finite = np.isfinite(xs) & np.isfinite(ys)
    x0, x1 = np.min(xs[finite]), np.max(xs[finite])
    y0, y1 = np.min(ys[finite]), np.max(ys[finite])
    x1, y1 = (x1 if x1 > x0 else x0 + 1), (y1 if y1 > y0 else y0 + 1)

    def to_px(x, y):
        px = MARGIN + (np.asarray(x, float) - x0) / (x1 - x0) * (width - 2 * MARGIN)
        py = height - MARGIN - (np.asarray(y, float) - y0) / (y1 - y0) * (height - 2 * MARGIN)
        return px, py

    cv2.rectangle(image, (MARGIN, MARGIN), (width - MARGIN, height - MARGIN), (0, 0, 0), 1)
    for k, (x, y, label) in enumerate(series):
        px, py = to_px(x, y)
        ok = np.isfinite(px) & np.isfinite(py)
        points = np.stack([px, py], axis=1)
        for run in np.split(np.arange(len(px)), np.flatnonzero(~ok)):
            run = run[ok[run]]
            if len(run) > 1:
                cv2.polylines(image, [np.round(points[run]).astype(np.int32)], False,
                              COLOURS[k % len(COLOURS)], 2, cv2.LINE_AA)
        cv2.putText(image, label, (MARGIN + 8, MARGIN + 18 + 18 * k), cv2.FONT_HERSHEY_SIMPLEX,
                    0.45, COLOURS[k % len(COLOURS)], 1, cv2.LINE_AA)
    for x, label in vlines:
        px, _ = to_px(x, y0)
        cv2.line(image, (int(px), MARGIN), (int(px), height - MARGIN), (120, 120, 120), 1)
        if label:
            cv2.putText(image, label, (int(px) + 3, height - MARGIN - 6), cv2.FONT_HERSHEY_SIMPLEX,
                        0.4, (80, 80, 80), 1, cv2.LINE_AA)
    text = cv2.FONT_HERSHEY_SIMPLEX
    cv2.putText(image, title, (MARGIN, 30), text, 0.55, (0, 0, 0), 1, cv2.LINE_AA)
    cv2.putText(image, xlabel, (width // 2 - 60, height - 15), text, 0.45, (0, 0, 0), 1, cv2.LINE_AA)
    cv2.putText(image, ylabel, (5, MARGIN - 10), text, 0.45, (0, 0, 0), 1, cv2.LINE_AA)
    for value, (x, y) in ((x0, (MARGIN, height - MARGIN + 15)), (x1, (width - MARGIN - 30, height - MARGIN + 15))):
        cv2.putText(image, f"{value:.4g}", (x, y), text, 0.4, (0, 0, 0), 1, cv2.LINE_AA)
    for value, (x, y) in ((y0, (5, height - MARGIN)), (y1, (5, MARGIN + 5))):
        cv2.putText(image, f"{value:.3g}", (x, y), text, 0.4, (0, 0, 0), 1, cv2.LINE_AA)
    return image


def _first_frame(path: str) -> np.ndarray:
    return next(iter_frames(path, max_frames=1))


def threshold_figure(frame: np.ndarray) -> np.ndarray:
    """Fig. 4: the intensity histogram (log counts), its curvature, and the threshold T."""
    hist = intensity_histogram(intensity(frame))
    t = curvature_threshold(hist)
    levels = np.arange(256)
    curvature = histogram_curvature(hist)
    scaled = curvature / max(np.abs(curvature).max(), 1e-12) * np.log10(max(hist.max(), 10))
    return line_chart([(levels, np.log10(1 + hist), "log10(1 + count)"),
                       (levels, scaled, "curvature (scaled)")],
                      "Fig. 4: intensity histogram and its curvature", "intensity I", "",
                      [(t, f"T = {t}")])


def hue_figure(frame: np.ndarray, settings: Settings) -> np.ndarray | None:
    """Fig. 6: the hue histogram of the largest two-hue blob in a frame, with its Otsu split."""
    gray = intensity(frame)
    mask = binarise(gray, curvature_threshold(intensity_histogram(gray)))
    count, labels, stats, _ = cv2.connectedComponentsWithStats(mask, connectivity=8)
    best = None
    for label in np.argsort(-stats[1:, cv2.CC_STAT_AREA]) + 1:
        x, y, w, h, _ = stats[label]
        hue, sat, value = hsv(frame[y:y + h, x:x + w])
        coloured = (labels[y:y + h, x:x + w] == label) & (sat >= settings.min_saturation) \
            & (value >= settings.min_hue_value)
        if coloured.sum() < 8:
            continue
        threshold, low, high, _ = otsu_hue_classes(hue[coloured])
        if min(abs(low - high), 360 - abs(low - high)) >= settings.split_min_hue_gap:
            best = (hue[coloured], threshold, low, high)
            break
    if best is None:
        return None
    hues, threshold, low, high = best
    counts = np.bincount(np.round(hues).astype(int) % 360, minlength=360)
    return line_chart([(np.arange(360), counts, "pixels per hue degree")],
                      f"Fig. 6: hue histogram of two overlapping lamps (peaks {low:.0f}, {high:.0f})",
                      "hue (degrees)", "", [(threshold, f"Otsu {threshold:.0f}")])


def sync_figures(capture: Capture, segment: str | None = None) -> dict[str, np.ndarray]:
    """Figs. 10-12 for one segment (default: the limb that moves most forward and back)."""
    if segment is None:
        limbs = [i for i, x in enumerate(SEGMENTS) if x.name.startswith(("upper_arm", "forearm",
                                                                         "thigh", "shin"))]
        spread = [np.nanstd(forward_offsets(capture.tracks[_side(SEGMENTS[i].child)].xy,
                                            _side(SEGMENTS[i].child))[:, i]) for i in limbs]
        s = limbs[int(np.nanargmax(spread))]
    else:
        s = [x.name for x in SEGMENTS].index(segment)
    name, child = SEGMENTS[s].name, SEGMENTS[s].child
    view = _side(child)
    side, front = capture.tracks[view], capture.tracks["front"]
    forward = forward_offsets(side.xy, view)[:, s]
    axis, tip = LAMP_INDEX[SEGMENTS[s].axis], LAMP_INDEX[child]
    length = np.linalg.norm(front.xy[:, tip] - front.xy[:, axis], axis=-1)
    base = np.nanpercentile(length, 98)
    reach = np.sqrt(np.maximum(base ** 2 - length ** 2, 0.0))
    fb = np.degrees(np.arccos(np.clip(length / base, 0, 1)))
    fb_all = np.zeros((len(fb), len(SEGMENTS)))
    fb_all[:, s] = np.nan_to_num(fb)
    events = crossings(fb_all)[s]
    frames = np.arange(len(length))
    mapped = forward[capture.sync[view]]
    return {
        "fig10_side_forward_back": line_chart(
            [(np.arange(len(forward)), forward, f"{child} forward of {SEGMENTS[s].axis} (px)")],
            f"Fig. 10: forward-back of {child} in the {view} take", f"{view} frame", "px"),
        "fig11_front_length": line_chart(
            [(frames, length, f"{name} length (px)"),
             (frames, np.full_like(length, base), "base length")],
            f"Fig. 11: {name} length in the front take; crossings marked", "front frame", "px",
            [(e, "") for e in events]),
        "fig12_sync": line_chart(
            [(frames, reach, "front: out-of-plane reach from foreshortening (px)"),
             (frames, mapped, f"{view}: forward offset through the warp (px)")],
            f"Fig. 12: {name}, {view} take synced to the front", "front frame", "px",
            [(e, "") for e in events]),
    }


def _side(lamp: str) -> str:
    return "left" if lamp.endswith(".L") else "right"


def write_plots(capture: Capture, folder: str, settings: Settings | None = None) -> list[str]:
    """Write the paper's figures for a capture as PNG files in folder; returns their paths.

    Raises OSError, naming the file, when one cannot be written.
    """
    settings = settings or Settings()
    os.makedirs(folder, exist_ok=True)
    figures = {"fig04_threshold": threshold_figure(_first_frame(capture.tracks["front"].info.path))}
    for view in ("right", "left", "front"):
        if view in capture.tracks:
            hue = hue_figure(_first_frame(capture.tracks[view].info.path), settings)
            if hue is not None:
                figures["fig06_hue_split"] = hue
                break
    if capture.sync:
        figures.update(sync_figures(capture))
    written = []
    for name, image in figures.items():
        path = os.path.join(folder, f"{name}.png")
        if not cv2.imwrite(path, image):
            raise OSError(errno.EIO, "OpenCV could not write the plot there", path)
        written.append(path)
    return written
