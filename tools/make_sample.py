"""Write lampcap's committed sample: three synthetic takes of jumping jacks and their truth.

The motion is real motion capture (CMU subject 13, trial 29: jumping jacks, side twists, bending,
squats; 120 fps, Y up, 1 unit = 0.056444 m). The repository carries only the stretch it uses,
``sample_blend/mocap/13_29_clip.bvh`` (0.12-4.37 s of the trial, four jumping jacks, at 60 fps),
so nothing here reads outside the repository unless asked to::

    python tools/make_sample.py                         # sample_blend/jumping_jacks from the clip
    python tools/make_sample.py --out /tmp/jj --codec mjpg --size 640x480
    python tools/make_sample.py --list BVH              # when do the arms go overhead?
    python tools/make_sample.py --clip-from /path/to/13_29.bvh   # rewrite the clip first

Each take (front, left, right) is its own performance: its own lead-in standing in the first pose
and its own gentle time warp (core/synth/takes.py). Writes front.mp4, left.mp4, right.mp4 and
truth.npz (keys documented in core/synth/takes.py).

Why 0.12 s: frame 0 of 13_29 is a T-pose and the jumps start at once. Each take holds its first
pose through its lead-in, and the first frames are where lampcap identifies the lamps, so the clip
starts where every lamp a view should see (lamps.EXPECTED_VISIBLE) is visible and the encoded
first frames of all three views are identified by core.identify: arms half raised on the way up.
Nearby starts fail in a side view: a hanging forearm hides its side's hip, or a lamp lies 5-6 px
from another (wrist.L by the waist, the neck by a shoulder) and the blobs merge.
The 3dsMax-friendly CMU conversion (131_01.bvh) uses the same 0.056444 m unit: its rest skeleton
is 24.3 units (1.37 m) from toe to head end against 26.8 (1.51 m) for subject 13, its ankles rest
1.4 units (8 cm) above its floor and its walking pace peaks at 22 units/s (1.3 m/s).
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from package import ROOT, load_lampcap

load_lampcap()
from lampcap.core.lamps import LAMP_INDEX  # noqa: E402
from lampcap.core.synth import bvh, motion, takes  # noqa: E402

CREDITS = ("The data used in this project was obtained from mocap.cs.cmu.edu. "
           "The database was created with funding from NSF EIA-0196217.\n")


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--bvh", type=Path, default=ROOT / "sample_blend/mocap/13_29_clip.bvh",
                   help="motion to perform (default: the committed clip)")
    p.add_argument("--start", type=float, default=0.0, help="start in the BVH, seconds")
    p.add_argument("--end", type=float, default=None,
                   help="end in the BVH, seconds (default: the last frame)")
    p.add_argument("--out", type=Path, default=ROOT / "sample_blend/jumping_jacks")
    p.add_argument("--fps", type=float, default=20.0)
    p.add_argument("--size", default="320x240", help="WIDTHxHEIGHT")
    p.add_argument("--codec", choices=("h264", "mjpg"), default="h264")
    p.add_argument("--crf", type=int, default=23, help="x264 quality (h264 only)")
    p.add_argument("--calibration-s", type=float, default=0.6,
                   help="each take starts in the calibration pose (standing, arms 30 degrees "
                        "below horizontal) and eases into the motion over this many seconds; "
                        "0: start in the motion's first pose")
    p.add_argument("--seed", type=int, default=13, help="seeds the takes' plans and noise")
    p.add_argument("--list", type=Path, metavar="BVH",
                   help="print when the wrists are above the head in BVH, then stop")
    p.add_argument("--clip-from", type=Path, metavar="BVH",
                   help="first write --bvh as a clip of this file (see --clip-*)")
    p.add_argument("--clip-start", type=float, default=0.12)
    p.add_argument("--clip-end", type=float, default=4.37)
    p.add_argument("--clip-fps", type=float, default=60.0)
    return p.parse_args(argv)


def list_overhead(path: Path) -> None:
    """Print, every 0.1 s, how far the lower wrist is above the head (metres)."""
    perf = motion.motion_from_bvh(bvh.read_bvh(path))
    wrists = perf.lamps[:, [LAMP_INDEX["wrist.R"], LAMP_INDEX["wrist.L"]], 2].min(axis=1)
    above = wrists - perf.lamps[:, LAMP_INDEX["head"], 2]
    for k in range(0, len(above), max(1, int(round(perf.fps / 10)))):
        print(f"{k / perf.fps:7.2f} s  wrists-over-head {above[k]:+.2f} m  "
              + "#" * int(max(0.0, above[k] + 0.3) * 60))


def write_clip(source: Path, dest: Path, start: float, end: float, fps: float) -> None:
    """Write frames start..end s of `source`, downsampled to about `fps`, with the credits."""
    full = bvh.read_bvh(source)
    step = max(1, int(round(full.fps / fps)))
    first, last = int(round(start * full.fps)), int(round(end * full.fps))
    dest.parent.mkdir(parents=True, exist_ok=True)
    bvh.write_bvh(full, dest, slice(first, last + 1, step))
    (dest.parent / "CREDITS.txt").write_text(
        CREDITS + f"\n{dest.name}: frames {first}-{last} (every {step}) of CMU trial "
        f"{source.stem}.bvh (cgspeed's MotionBuilder-friendly BVH conversion).\n")
    print(f"wrote {dest} ({dest.stat().st_size / 1024:.0f} KB)")


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    if args.list:
        list_overhead(args.list)
        return 0
    if args.clip_from:
        write_clip(args.clip_from, args.bvh, args.clip_start, args.clip_end, args.clip_fps)
    width, height = (int(v) for v in args.size.lower().split("x"))
    perf = motion.motion_from_bvh(bvh.read_bvh(args.bvh), args.start, args.end)
    if args.calibration_s > 0:
        perf = motion.with_calibration(perf, blend_s=args.calibration_s)
    truth = takes.make_takes(perf, args.out, fps=args.fps, size=(width, height),
                             codec=args.codec, crf=args.crf, seed=args.seed,
                             source=f"{args.bvh.name}, {perf.duration:.2f} s from {args.start} s")
    loaded = takes.load_truth(truth)
    for view, vt in loaded.views.items():
        path = args.out / vt.video
        print(f"{view:5s}: {path} {len(vt.perf_time)} frames, lead-in {vt.lead_in_frames}, "
              f"{path.stat().st_size / 1024:.0f} KB")
    print(f"truth: {truth} ({truth.stat().st_size / 1024:.0f} KB); "
          f"performance {perf.duration:.2f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
