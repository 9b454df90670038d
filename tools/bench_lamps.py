"""Detection against lamp size (issue 15): big, soft lamps at 320x240, 1080p and 4K.

    .venv/bin/python tools/bench_lamps.py                  # the table, printed
    .venv/bin/python tools/bench_lamps.py --sizes 1920x1080 --radii 2,20 --rounds 1

tools/bench.py calls these for its parts (f) and (g). Takes are rendered once into bench/tmp/lamps
(git-ignored) with render.lamp_size_style: every lamp a disc of the same radius in pixels,
sharp at 2 px, defocused with a coloured glow reaching 2.5 radii at 40 px.

- ``bench_lamp_sizes``: per frame, detection (``detect_stream`` on the decoded frames, as a
  capture runs) against OpenCV decoding the same H.264 frames, interleaved round by round, in
  wall time and in this process's CPU time (all its threads: the figure that load from
  other jobs on a shared machine moves least); with
  detection at full resolution whatever the lamps' size (``reduced.REDUCE_AREAS = {}``: big
  lamps are otherwise found at a reduced resolution, core/detection/reduced.py), in the same
  rounds; with
  recall and centroid RMSE against the projected truth (visible lamps within 2 px at 240 rows,
  scaled, plus a fifth of the radius: a lamp partly hidden by the body has its centroid moved);
  min_lamp_area lowered where small lamps in a large frame would count as noise
  (``sweep_settings``).
- ``lamp_capture_takes``: three 1080p takes of jumping jacks with 20 px lamps (130 frames each),
  for a whole capture against decoding them; ``lamp_4k_takes``: the same upscaled to 4K (40 px
  lamps) and looped to a minute, for peak memory.
"""
from __future__ import annotations

import argparse
import subprocess
import sys
from pathlib import Path

import numpy as np

from bench_takes import BENCH_TMP, MOCAP, ffmpeg, long_take
from package import load_lampcap
from timing import clock, cpu_seconds, decode_seconds, median

load_lampcap()
from lampcap.core.detection import reduced  # noqa: E402
from lampcap.core.detection.detect import detect_stream  # noqa: E402
from lampcap.core.detection.threshold import frame_threshold  # noqa: E402
from lampcap.core.files.video import iter_frames  # noqa: E402
from lampcap.core.lamps import VIEWS  # noqa: E402
from lampcap.core.settings import Settings  # noqa: E402
from lampcap.core.synth import bvh, camera, motion, render, takes  # noqa: E402
from lampcap.core.synth.encode import VideoWriter  # noqa: E402

#: Frame sizes and lamp radii (pixels) of the sweep.
LAMP_SIZES = ((320, 240), (1920, 1080), (3840, 2160))
LAMP_RADII = (2, 5, 10, 20, 40)
#: Frames per take of the sweep (spread over the jumping jacks).
SWEEP_FRAMES = 16
FOLDER = BENCH_TMP / "lamps"


def _jacks() -> motion.Motion:
    return motion.with_calibration(motion.motion_from_bvh(bvh.read_bvh(MOCAP / "13_29_clip.bvh")))


def sweep_take(size: tuple[int, int], radius: float) -> tuple[Path, np.ndarray, np.ndarray]:
    """(video, truth xy (n, 15, 2), visible (n, 15)) of the front view with lamps of radius
    pixels, rendered once."""
    FOLDER.mkdir(parents=True, exist_ok=True)
    path = FOLDER / f"front_{size[0]}x{size[1]}_r{radius:g}.mp4"
    truth = path.with_suffix(".npz")
    if not truth.exists():
        print(f"bench: rendering {path.name} (once)", flush=True)
        perf, cam = _jacks(), camera.standard_rig(*size)["front"]
        style, rng = render.lamp_size_style(radius), np.random.default_rng(15)
        xy, visible = [], []
        with VideoWriter(path, 20.0, size, "h264", 23) as writer:
            for t in np.linspace(0.0, perf.duration, SWEEP_FRAMES, endpoint=False):
                image, frame = render.render_frame(
                    cam, motion.lamp_positions_at(perf, np.array([t]))[0], style=style, rng=rng)
                writer.write(image)
                xy.append(frame.xy)
                visible.append(frame.visible)
        np.savez(truth, xy=np.array(xy), visible=np.array(visible))
    saved = np.load(truth)
    return path, saved["xy"], saved["visible"]


def _accuracy(dets, xy, visible, near: float) -> tuple[float, float]:
    """(recall, centroid RMSE in px) of detections against the visible lamps' truth."""
    found, squares, want = 0, [], 0
    for det, truth, seen in zip(dets, xy, visible):
        want += int(seen.sum())
        if not seen.any() or not len(det.xy):
            continue
        d = np.linalg.norm(truth[seen][:, None] - det.xy[None], axis=-1).min(axis=1)
        found += int((d <= near).sum())
        squares += list(d[d <= near] ** 2)
    return found / max(want, 1), float(np.sqrt(np.mean(squares))) if squares else float("nan")


def sweep_settings(height: int, radius: float) -> Settings:
    """Settings that keep lamps of this radius: min_lamp_area lowered (from its 8 px at 240 rows,
    scaled) to half a disc's area where a small lamp in a large frame would fall below it."""
    disc = 0.5 * np.pi * radius ** 2 * (240.0 / height) ** 2
    return Settings(min_lamp_area=min(Settings().min_lamp_area, disc))


def bench_lamp_sizes(rounds: int, sizes=LAMP_SIZES, radii=LAMP_RADII) -> list[dict]:
    """Per frame: detection against decoding at each size and lamp radius, rounds interleaved."""
    rows = []
    for size in sizes:
        for radius in radii:
            settings = sweep_settings(size[1], radius)
            path, xy, visible = sweep_take(size, radius)
            frames = list(iter_frames(str(path)))
            threshold = frame_threshold(frames[0])
            dec, det, old, dec_cpu, det_cpu, old_cpu = [], [], [], [], [], []
            for _ in range(rounds):
                cpu = cpu_seconds()
                seconds, count = decode_seconds(path)
                dec_cpu.append((cpu_seconds() - cpu) / count)
                dec.append(seconds / count)
                cpu = cpu_seconds()
                dets, seconds = clock(lambda: list(detect_stream(frames, settings, threshold)))
                det_cpu.append((cpu_seconds() - cpu) / len(frames))
                det.append(seconds / len(frames))
                saved = reduced.REDUCE_AREAS
                reduced.REDUCE_AREAS = {}                                   # full resolution
                try:
                    cpu = cpu_seconds()
                    full, seconds = clock(lambda: list(detect_stream(frames, settings,
                                                                     threshold)))
                    old_cpu.append((cpu_seconds() - cpu) / len(frames))
                finally:
                    reduced.REDUCE_AREAS = saved
                old.append(seconds / len(frames))
            near = 2.0 * size[1] / 240.0 + 0.2 * radius
            recall, rmse = _accuracy(dets, xy, visible, near)
            full_recall, full_rmse = _accuracy(full, xy, visible, near)
            area = np.concatenate([d.area for d in dets])
            rows.append({"size": f"{size[0]}x{size[1]}", "radius": radius,
                         "frames": len(frames), "decode": median(dec), "detect": median(det),
                         "before": median(old), "decode_cpu": median(dec_cpu),
                         "detect_cpu": median(det_cpu), "before_cpu": median(old_cpu),
                         "recall": recall, "rmse": rmse,
                         "before_recall": full_recall, "before_rmse": full_rmse,
                         "area": float(area.mean()) if len(area) else 0.0})
            r = rows[-1]
            print(f"bench: lamps {r['size']} r {radius:g}: detect {1e3 * r['detect']:.2f} ms, "
                  f"decode {1e3 * r['decode']:.2f} ms ({r['detect'] / r['decode']:.2f}x; CPU "
                  f"{1e3 * r['detect_cpu']:.2f} / {1e3 * r['decode_cpu']:.2f} ms, "
                  f"{r['detect_cpu'] / r['decode_cpu']:.2f}x), "
                  f"area {r['area']:.0f} px, recall {recall:.3f}, rmse {rmse:.3f}; full "
                  f"resolution {1e3 * r['before']:.2f} ms (CPU {1e3 * r['before_cpu']:.2f}), "
                  f"recall {full_recall:.3f}, rmse {full_rmse:.3f}", flush=True)
            del frames
    return rows


def lamp_capture_takes(radius: float = 20.0) -> list[str]:
    """The three 1080p takes of jumping jacks with lamps of radius px (rendered once)."""
    folder = FOLDER / f"jacks_1920x1080_r{radius:g}"
    if not (folder / "truth.npz").exists():
        print(f"bench: rendering {folder.name} (once)", flush=True)
        takes.make_takes(_jacks(), folder, size=(1920, 1080), seed=13,
                         style=render.lamp_size_style(radius), source="13_29_clip.bvh")
    return [str(folder / f"{v}.mp4") for v in VIEWS]


def lamp_4k_takes(seconds: float = 60.0) -> list[str]:
    """lamp_capture_takes upscaled to 3840x2160 (40 px lamps) and looped to `seconds`."""
    out = []
    for path in map(Path, lamp_capture_takes()):
        big = path.with_name(f"{path.stem}_4k.mp4")
        if not big.exists():
            subprocess.run([ffmpeg(), "-loglevel", "error", "-y", "-i", str(path), "-vf",
                            "scale=3840:2160", "-c:v", "libx264", "-preset", "ultrafast",
                            "-crf", "20", "-pix_fmt", "yuv420p", str(big)], check=True)
        out.append(str(long_take(big, seconds)))
    return out


def lamp_table(rows: list[dict]) -> list[str]:
    """The sweep's Markdown table."""
    lines = ["| size | lamp radius | mean blob area | decode | detection | ratio | goal met "
             "| CPU: decode | CPU: detection | CPU ratio "
             "| recall | RMSE (px) | full resolution: detection | ratio | CPU ratio | recall "
             "| RMSE (px) |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        ratio, before = r["detect"] / r["decode"], r["before"] / r["decode"]
        goal = "n/a" if r["size"] == "320x240" else ("yes" if ratio <= 1.0 else "no")
        lines.append(f"| {r['size']} | {r['radius']:g} px | {r['area']:,.0f} px | "
                     f"{1e3 * r['decode']:.2f} ms | {1e3 * r['detect']:.2f} ms | {ratio:.2f} | "
                     f"{goal} | {1e3 * r['decode_cpu']:.2f} ms | {1e3 * r['detect_cpu']:.2f} ms "
                     f"| {r['detect_cpu'] / r['decode_cpu']:.2f} | "
                     f"{100 * r['recall']:.1f}% | {r['rmse']:.3f} | "
                     f"{1e3 * r['before']:.2f} ms | {before:.2f} | "
                     f"{r['before_cpu'] / r['decode_cpu']:.2f} | "
                     f"{100 * r['before_recall']:.1f}% | {r['before_rmse']:.3f} |")
    return lines


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--rounds", type=int, default=3)
    parser.add_argument("--sizes", default="", help="e.g. 1920x1080,3840x2160 (default: all)")
    parser.add_argument("--radii", default="", help="e.g. 2,20 (default: all)")
    args = parser.parse_args(argv)
    sizes = (tuple(tuple(int(v) for v in s.split("x")) for s in args.sizes.split(","))
             if args.sizes else LAMP_SIZES)
    radii = tuple(float(r) for r in args.radii.split(",")) if args.radii else LAMP_RADII
    print("\n".join(lamp_table(bench_lamp_sizes(args.rounds, sizes, radii))))
    return 0


def bench_lamp_capture(rounds: int) -> dict:
    """A whole capture (pipeline.capture) of the three 1080p takes with 20 px lamps against
    decoding them one after the other, rounds interleaved; wall and CPU seconds of each."""
    from lampcap.core import pipeline

    paths = lamp_capture_takes()
    runs = {"decode": [], "capture": [], "decode_cpu": [], "capture_cpu": []}
    frames = 0
    for _ in range(rounds):
        cpu, seconds, frames = cpu_seconds(), 0.0, 0
        for p in paths:
            s, n = decode_seconds(Path(p))
            seconds, frames = seconds + s, frames + n
        runs["decode_cpu"].append(cpu_seconds() - cpu)
        runs["decode"].append(seconds)
        cpu = cpu_seconds()
        _, seconds = clock(pipeline.capture, *paths)
        runs["capture"].append(seconds)
        runs["capture_cpu"].append(cpu_seconds() - cpu)
    row = {"frames": frames, **{k: median(v) for k, v in runs.items()}}
    print(f"bench: capture 1080p, 20 px lamps: {row['capture']:.2f} s vs decode "
          f"{row['decode']:.2f} s ({row['capture'] / row['decode']:.2f}x)", flush=True)
    return row


def bench_lamp_memory() -> dict:
    """Peak RSS of a whole capture of three 4K takes of a minute (40 px lamps), in a process of
    its own (tools/bench_children.py)."""
    from bench_children import run_child

    row = run_child("capture", *lamp_4k_takes(60.0))
    print(f"bench: memory 4K capture: {row['peak_rss_mb']:.0f} MB", flush=True)
    return row


def lamp_sections(sweep: list[dict], capture: dict | None, memory: dict | None) -> list[str]:
    """tools/bench.py's parts (f) and (g) as Markdown."""
    lines = []
    if sweep:
        lines += ["## (f) Detection against lamp size vs decoding", "",
                  f"Front view of the jumping jacks, {SWEEP_FRAMES} frames per take, H.264 crf "
                  "23; every lamp a disc of the given radius (`render.lamp_size_style`: sharp "
                  "at 2 px, a coloured glow to 2.5 radii at 40 px). Detection: `detect_stream` "
                  "on the decoded frames; decoding: OpenCV, the same frames, interleaved round "
                  "by round; \"full resolution\": the same detection with big lamps not "
                  "reduced (`reduced.REDUCE_AREAS = {}`), in the same rounds. "
                  "Goal (issue 15): ratio <= 1.0 at 1080p and 4K for every radius. "
                  "min_lamp_area is lowered where a small lamp in a large frame would count "
                  "as noise; RMSE against the projected centre (a lamp the body partly hides, "
                  "or two merged lamps, move a big blob's centroid).", "", *lamp_table(sweep), ""]
    if capture or memory:
        lines += ["## (g) Big lamps: whole capture and memory", "",
                  "| what | frames | lampcap | reference | ratio | goal | met |",
                  "|---|---|---|---|---|---|---|"]
    if capture:
        ratio = capture["capture"] / capture["decode"]
        lines.append(f"| whole capture, three 1080p takes, 20 px lamps (CPU: capture "
                     f"{capture['capture_cpu']:.1f} s, decoding {capture['decode_cpu']:.1f} s) "
                     f"| {capture['frames']} | {capture['capture']:.2f} s | decode x3 "
                     f"{capture['decode']:.2f} s | {ratio:.2f} | <= 1.6 | "
                     f"{'yes' if ratio <= 1.6 else 'no'} |")
    if memory:
        mb = memory["peak_rss_mb"]
        lines.append(f"| peak RSS, whole capture of three 4K takes of 1 min (40 px lamps) | "
                     f"{memory['frames']} | {mb:.0f} MB | | | < 500 MB | "
                     f"{'yes' if mb < 500 else 'no'} |")
    return lines + [""] if lines else lines


if __name__ == "__main__":
    sys.exit(main())
