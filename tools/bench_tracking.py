"""Benchmark lampcap's detection and tracking against two peers on synthetic takes with truth.

    .venv/bin/python tools/bench_tracking.py                    # all takes -> docs/TRACKING.md
    .venv/bin/python tools/bench_tracking.py --takes twist_320 --no-write
    .venv/bin/python tools/bench_tracking.py --no-peers --no-timing
    .venv/bin/python tools/bench_tracking.py --stills docs/img      # the overlay pictures

The takes are rendered from real motion capture (CMU; sample_blend/mocap, see CREDITS.txt) with
the dark body hiding lamps behind it, then encoded like a camera would (H.264 or Motion JPEG).
They are written once to bench/tmp/ (git-ignored) and reused while their recipe is unchanged.

Each view of each take is tracked by:

- lampcap: ``core.tracking.views.track_take`` (detection, first-frame identification, tracking,
  gap filling), exactly as a capture runs it;
- trackpy: ``trackpy.locate`` on the intensity image, then ``NearestVelocityPredict().link_df``
  (trackpy's linker with its constant-velocity predictor);
- OpenCV's ``SimpleBlobDetector`` with greedy nearest-neighbour linking.

A peer's tracks get lamp identities by the first frame: each track present in frame 0 is the
lamp whose true centre is nearest (a minimum-cost matching); tracks born later are nobody.

The figures (core.metrics.track_scores): identity accuracy = reported visible lamp-frames that lie
on their own lamp; recall = visible lamp-frames found on their own lamp; swaps = frames at which a
lamp's point moves onto another visible lamp (two lamps trading places count two), unless the two
lamps' true centres lie within the tolerance of each other (coincident: counted on their own);
ghosts = points
claimed as seen that lie on no true position of their lamp; RMSE = centroid error of measured
points on their own lamp. "On" a lamp means within 2 px (at 240 rows, scaled with the height) of
its true projected centre, and no other visible lamp nearer.
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

import numpy as np

from doubt_tables import NONE, doubt_of, take_doubt_table
from bench_takes import BENCH_TMP, TAKES, BenchTake, make_take, take_named
from overlay_stills import write_stills
from package import ROOT, load_lampcap
from peers import identify_by_first_frame, track_blob_detector, track_trackpy
from timing import clock, machine
from tracking_tables import (Row, shared_rmse_table, table, timing_table, view_table,
                             write_markdown)

load_lampcap()
from lampcap.core import metrics  # noqa: E402
from lampcap.core.detection.detect import detect_stream  # noqa: E402
from lampcap.core.detection.threshold import (  # noqa: E402
    curvature_threshold, intensity, intensity_histogram)
from lampcap.core.errors import LampcapError  # noqa: E402
from lampcap.core.files.video import iter_frames, read_info  # noqa: E402
from lampcap.core.lamps import LAMPS, MEASURED, MISSING, VIEWS  # noqa: E402
from lampcap.core.settings import Settings  # noqa: E402
from lampcap.core.synth import takes  # noqa: E402
from lampcap.core.tracking.identify import calibrated_hues, identify_first_frame  # noqa: E402
from lampcap.core.tracking.tracker import track_frames  # noqa: E402
from lampcap.core.tracking.doubt import doubtful_stretches  # noqa: E402
from lampcap.core.tracking.views import track_take  # noqa: E402

#: Identity tolerance at 240 rows (scaled with the frame height).
RADIUS_PX = 2.0
#: Per take scored: lampcap's doubtful stretches, and how well they cover its wrong lamp-frames.
DOUBT: dict[str, tuple[int, "metrics.DoubtScores"]] = {}


# --- lampcap's tracks (the peers' are in tools/peers.py) --------------------------------------

def track_lampcap(video: str, view: str) -> tuple[np.ndarray, np.ndarray, list[dict]]:
    """lampcap's tracks of one take: (F, 15, 2) positions, (F, 15) states, and its doubtful
    stretches (core.tracking.doubt) as a capture's report.json lists them.

    A take lampcap refuses (LampcapError, e.g. lamps not found in frame 0) scores as all missing.
    """
    info = read_info(video)
    settings = Settings()
    try:
        track, _ = track_take(info, view, settings)
    except LampcapError as error:
        print(f"lampcap: {video}: {error}", file=sys.stderr)
        frames = sum(1 for _ in iter_frames(video))
        return (np.full((frames, len(LAMPS), 2), np.nan),
                np.full((frames, len(LAMPS)), MISSING, np.uint8), [])
    half = 0.5 * settings.search_window * settings.scale(info.height)
    return track.xy, track.state, [s.as_dict() for s in doubtful_stretches(track, half)]


# --- measuring ------------------------------------------------------------------------------

def clean_errors(xy: np.ndarray, state: np.ndarray, true_xy: np.ndarray, visible: np.ndarray,
                 radius: float) -> tuple[np.ndarray, np.ndarray]:
    """(F, 15) lamp-frames measured on their own lamp (as track_scores' RMSE counts them), and
    every point's distance to its lamp's true centre (px)."""
    on = metrics.lamp_under(xy, true_xy, visible, radius)
    clean = (on == np.arange(xy.shape[1])) & (state == MEASURED)
    return clean, np.linalg.norm(xy - true_xy, axis=-1)


def score_take(take: BenchTake, folder: Path, peers: bool) -> list[Row]:
    """Score lampcap (and the peers) on every view of one take."""
    truth = takes.load_truth(folder / "truth.npz")
    radius = RADIUS_PX * truth.height / 240.0
    rows = {name: Row(take.name, name, None) for name in
            (("lampcap", "trackpy", "blob+NN") if peers else ("lampcap",))}
    for view in VIEWS:
        vt = truth.views[view]
        video = str(folder / vt.video)
        xy, state, stretches = track_lampcap(video, view)
        results = {"lampcap": (xy, state)}
        if peers:
            results["trackpy"] = identify_by_first_frame(
                track_trackpy(video, view, truth.height), vt.xy, vt.visible, radius)
            results["blob+NN"] = identify_by_first_frame(
                track_blob_detector(video, view, truth.height), vt.xy, vt.visible, radius)
        n = min(len(vt.xy), *(len(xy) for xy, _ in results.values()))
        errors = {}
        for name, (xy, state) in results.items():
            args = (xy[:n], state[:n], vt.xy[:n], vt.visible[:n], radius)
            s = metrics.track_scores(*args)
            errors[name] = clean_errors(*args)
            row = rows[name]
            row.per_view[view] = s
            row.scores = s if row.scores is None else row.scores + s
        count, before = DOUBT.get(take.name, (0, NONE))
        DOUBT[take.name] = (count + len(stretches), before + doubt_of(
            xy, state, vt.xy, vt.visible, radius, stretches, view))
        ours, our_error = errors["lampcap"]
        for peer in results.keys() - {"lampcap"}:
            theirs, their_error = errors[peer]
            both = ours & theirs
            add = np.array([both.sum(), np.square(our_error[both]).sum(),
                            np.square(their_error[both]).sum()])
            shared = rows["lampcap"].shared
            shared[peer] = shared.get(peer, np.zeros(3)) + add
    return list(rows.values())


def time_stages(video: str, frames: int = 60) -> dict[str, float]:
    """Milliseconds per frame to decode, to detect, and to track (and to identify, once),
    measured side by side on the first frames of one take: decoding and detection as means
    over the frames (detection runs in batches), tracking as the median step."""
    settings = Settings()
    fps = read_info(video).fps
    decoded, seconds = clock(list, iter_frames(video, frames))
    decode = seconds / len(decoded)
    threshold = curvature_threshold(intensity_histogram(intensity(decoded[0])))
    # in batches of frames, as a capture detects (detect_stream)
    detections, seconds = clock(list, detect_stream(decoded, settings, threshold))
    detecting = seconds / len(decoded)
    height = int(decoded[0].shape[0])
    t0 = time.perf_counter()
    chosen = identify_first_frame(detections[0], "front", settings, frame_height=height)
    hues = calibrated_hues(detections[0], chosen, settings.palette)
    identifying = time.perf_counter() - t0
    tracking, steps = [], track_frames(detections, chosen, fps, height, settings, hues)
    while True:
        t0 = time.perf_counter()
        if next(steps, None) is None:
            break
        tracking.append(time.perf_counter() - t0)
    return {"decode_ms": 1e3 * decode, "detect_ms": 1e3 * detecting,
            "identify_ms": 1e3 * identifying, "track_ms": 1e3 * float(np.median(tracking[1:])),
            "frames": len(decoded)}


def machine_line() -> str:
    """The machine, as the docs' tracking section names it."""
    facts = machine()
    return (f"{facts['processor']}, {facts['cpu_count']} cores, Python {facts['python']}, "
            f"OpenCV {facts['opencv']}")


# --- the command line ------------------------------------------------------------------------

def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--takes", nargs="*", default=None, help="names of takes to run (default all)")
    p.add_argument("--cache", type=Path, default=BENCH_TMP, help="where the takes are rendered")
    p.add_argument("--out", type=Path, default=ROOT / "docs" / "TRACKING.md")
    p.add_argument("--no-write", action="store_true", help="print the tables only")
    p.add_argument("--no-peers", action="store_true", help="lampcap only")
    p.add_argument("--no-timing", action="store_true", help="skip the decode/detect/track timing")
    p.add_argument("--stills", type=Path, metavar="DIR",
                   help="only write the docs' overlay stills (PNG) of twist_320 into DIR")
    return p.parse_args(argv)


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    if args.stills:
        for path in write_stills(make_take(take_named("twist_320"), args.cache), args.stills):
            print(f"wrote {path} ({path.stat().st_size // 1024} KB)", file=sys.stderr)
        return 0
    chosen = [t for t in TAKES if args.takes is None or t.name in args.takes]
    started = time.perf_counter()
    rows, folders = [], {}
    for take in chosen:
        t0 = time.perf_counter()
        folders[take.name] = make_take(take, args.cache)
        t1 = time.perf_counter()
        rows.extend(score_take(take, folders[take.name], peers=not args.no_peers))
        print(f"{take.name}: made in {t1 - t0:.0f} s, scored in {time.perf_counter() - t1:.0f} s",
              file=sys.stderr)
    timings = {}
    if not args.no_timing:
        for name, label in (("twist_320", "320x240"), ("twist_1080p60", "1920x1080")):
            folder = folders.get(name) or make_take(take_named(name), args.cache)
            timings[label] = time_stages(str(folder / "front.mp4"))
    text = {"table": table(rows), "shared": shared_rmse_table(rows), "views": view_table(rows),
            "timing": timing_table(timings) if timings else "", "machine": machine_line(),
            "seconds": time.perf_counter() - started}
    print(text["table"], text["shared"], text["views"], text["timing"], take_doubt_table(DOUBT),
          sep="\n\n")
    if not args.no_write and args.takes is None:
        write_markdown(args.out, text)
        print(f"wrote {args.out}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
