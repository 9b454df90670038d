"""Where a capture's time goes, stage by stage, with the full-frame detection (before) and now.

    .venv/bin/python tools/profile_stages.py --out docs/PROFILE.md

A per-stage timer (wall clock, perf_counter) over the three takes of the bench's synthetic
jumping jacks (tools/bench_takes.py renders them to bench/tmp/) at 320x240, 640x480 and
1920x1080. Stages are timed one after the other in one thread, so they add up; the capture
itself overlaps decoding with the rest (core/files/stream.py).

- decode: OpenCV VideoCapture.read of every frame.
- intensity/threshold: before, HSI intensity of the whole frame + binarisation and opening;
  now, the lattice pass and the regions of interest (core/detection/regions.py), for a batch
  of frames at a time (detect.detect_stream's batches, as a capture runs).
- components: before, connected components of the whole frame; now, the batch's regions
  copied into one mosaic, its intensity, opening and labelling, and gathering each kept
  blob's pixels.
- hue/split: the rest of detection: colour test, centroids, mean hue, hue split.
- identification, tracking (incl. gap filling), sync/solve (reconstruct.modes.joints_from_tracks).
"""
from __future__ import annotations

import argparse
import math
import os
import sys
import time
from pathlib import Path

import cv2
import numpy as np

from bench_takes import SIZES, jacks_folder
from package import load_lampcap
from timing import clock, decode_seconds

load_lampcap()
from lampcap.core.detection import regions  # noqa: E402
from lampcap.core.detection.detect import batch_frames, detect, detect_stream  # noqa: E402
from lampcap.core.detection.sparse import detect_frames_sparse  # noqa: E402
from lampcap.core.detection.threshold import (  # noqa: E402
    binarise, curvature_threshold, intensity, intensity_histogram)
from lampcap.core.files.video import iter_frames, read_info  # noqa: E402
from lampcap.core.lamps import VIEWS  # noqa: E402
from lampcap.core.reconstruct.modes import joints_from_tracks  # noqa: E402
from lampcap.core.settings import Settings  # noqa: E402
from lampcap.core.tracking.identify import identify_first_frame  # noqa: E402
from lampcap.core.tracking.gaps import fill_gaps  # noqa: E402
from lampcap.core.tracking.tracker import track_frames  # noqa: E402
from lampcap.core.tracking.views import track_take  # noqa: E402

STAGES = ("decode", "intensity/threshold", "components", "hue/split", "identification",
          "tracking", "sync/solve")


def profile_size(size) -> tuple[dict, dict, int]:
    """(before, now, frames): each stage's wall seconds over the three takes at this size."""
    folder = jacks_folder(size)
    settings = Settings()
    before = dict.fromkeys(STAGES, 0.0)
    now = dict.fromkeys(STAGES, 0.0)
    frames_total = 0
    for view in VIEWS:
        path = folder / f"{view}.mp4"
        seconds, count = decode_seconds(path)
        before["decode"] += seconds
        now["decode"] += seconds
        frames = list(iter_frames(str(path)))
        frames_total += len(frames)
        threshold = curvature_threshold(intensity_histogram(intensity(frames[0])))
        min_area = settings.min_area(frames[0].shape[0])
        bright = int(math.ceil(settings.min_hue_value * 255.0 - 1e-6)) // 3
        min_hits = regions.min_hits(min_area)
        for frame in frames:  # before: the full-frame pass, split into its stages
            mask, t_mask = clock(lambda f: binarise(intensity(f), threshold), frame)
            _, t_cc = clock(lambda m: cv2.connectedComponentsWithStats(m, connectivity=8), mask)
            _, t_all = clock(lambda f: detect(f, settings, threshold, sparse=False), frame)
            before["intensity/threshold"] += t_mask
            before["components"] += t_cc
            before["hue/split"] += max(t_all - t_mask - t_cc, 0.0)
        batch = batch_frames(*frames[0].shape[:2])
        for start in range(0, len(frames), batch):  # now: a batch of frames at a time
            chunk = frames[start:start + batch]
            _, t_roi = clock(regions.frame_regions, chunk, threshold, min_hits)
            _, t_blobs = clock(regions.find_blobs_in, chunk, threshold, min_area, bright, 3)
            _, t_sparse = clock(detect_frames_sparse, chunk, settings, threshold)
            now["intensity/threshold"] += t_roi
            now["components"] += max(t_blobs - t_roi, 0.0)
            now["hue/split"] += max(t_sparse - t_blobs, 0.0)
        for key, sparse in (("before", False), ("now", True)):
            dets = (list(detect_stream(frames, settings, threshold)) if sparse else
                    [detect(f, settings, threshold, sparse=False) for f in frames])
            chosen, t_id = clock(identify_first_frame, dets[0], view, settings)
            started = time.perf_counter()
            rows = list(track_frames(dets, chosen, 20.0, frames[0].shape[0], settings))
            fill_gaps(np.array([r[0] for r in rows]), np.array([r[1] for r in rows]), 5)
            t_track = time.perf_counter() - started
            table = before if key == "before" else now
            table["identification"] += t_id
            table["tracking"] += t_track
        del frames
    tracks = {v: track_take(read_info(str(folder / f"{v}.mp4")), v, settings)[0]
              for v in VIEWS}
    _, t_solve = clock(joints_from_tracks, tracks, settings)
    before["sync/solve"] = now["sync/solve"] = t_solve
    return before, now, frames_total


def main(argv: list[str] | None = None) -> int:
    """Profile every size; print the tables and, with --out, write them (keeping the file's
    "Reading it" section)."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", type=Path)
    args = parser.parse_args(argv)
    lines = ["# Where the time goes", "",
             "Per-stage wall time of a capture of three takes (front, left, right; 372 frames in "
             "all) of the bench's synthetic jumping jacks, in milliseconds per frame, before "
             "issue 5 (full-frame detection, frame by frame) and now (core/regions.py, in batches "
             "of frames). Written by "
             "`.venv/bin/python tools/profile_stages.py --out docs/PROFILE.md` (a per-stage "
             "timer; its docstring defines the stages). Stages run one after the other in one "
             "thread here; in a capture, decoding runs in its own thread (core/stream.py), "
             "overlapped with the rest.", "",
             f"Load average (1 min) at the start: {os.getloadavg()[0]:.2f}.", ""]
    for size in SIZES:
        before, now, frames = profile_size(size)
        lines += [f"## {size[0]}x{size[1]}", "",
                  "| stage | before (ms/frame) | now (ms/frame) | share now |",
                  "|---|---|---|---|"]
        total_now = sum(now.values())
        for stage in STAGES:
            lines.append(f"| {stage} | {1e3 * before[stage] / frames:.3f} | "
                         f"{1e3 * now[stage] / frames:.3f} | "
                         f"{now[stage] / total_now:.0%} |")
        lines.append(f"| **all** | {1e3 * sum(before.values()) / frames:.3f} | "
                     f"{1e3 * total_now / frames:.3f} | |")
        lines.append("")
        print(f"profile: {size[0]}x{size[1]} done", flush=True)
    text = "\n".join(lines) + "\n"
    if args.out:
        args.out.parent.mkdir(parents=True, exist_ok=True)
        existing = args.out.read_text() if args.out.exists() else ""
        marker = "\n## Reading it\n"
        tail = existing[existing.index(marker):] if marker in existing else ""
        args.out.write_text(text + tail)
    print(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
