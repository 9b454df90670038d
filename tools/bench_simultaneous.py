"""Benchmark the simultaneous mode: takes filmed at once by two or three cameras (issue 17).

    .venv/bin/python tools/bench_simultaneous.py               # the set -> docs/SIMULTANEOUS.md
    .venv/bin/python tools/bench_simultaneous.py --takes jacks3_320 --no-write

Each capture is one performance of real motion capture (CMU 13_29, cgspeed's BVH conversion)
rendered by core.synth.simultaneous: cameras placed as in the harder set (pitched, rolled, off
90 degrees, at their own distance and height), each started by hand 0.3-2 s before or after
the front one (never a whole number of frames), some at 29.97 frames/s against the front's 30,
lamps hidden by any body part, motion blur, a dim room, H.264 at crf 28-34. Takes are rendered
once into bench/tmp/simultaneous (git-ignored) and reused while the recipe and core/synth are
unchanged. Each camera has its own field of view (a phone's main camera, 36-55 degrees
vertical). Each capture runs core.pipeline.capture in the simultaneous mode with the batch
script's default settings, the performer's height (given_height) and the front phone's field
of view to the nearest 5 degrees (given_fov). Recorded per capture:

- sync error: |solved - true| fractional side frame per front frame, mean over the front frames
  the side camera filmed (the worse side camera);
- reprojection RMS (px) per camera, as report.json gives it (the worst camera): of the
  observations the solve kept (mislabelled lamps left out), the smallest share kept of any
  camera beside it, and the RMS of every lamp measured against where the solve placed it;
- joint error (cm): each lamp's distance to its truth, median over lamps and frames, after one
  rigid motion (rotation and translation, no scale) aligns the whole take with the truth;
- bone-direction error (degrees, core.metrics.bone_direction_errors) after the same rotation,
  median and 95th percentile over bones and frames.
"""
from __future__ import annotations

import argparse
import hashlib
import json
import sys
import time
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np

from bench_real_takes import MOCAP_DIRS, find_mocap, generator_digest, rendered
from package import ROOT, load_lampcap

load_lampcap()
from lampcap.core import metrics  # noqa: E402
from lampcap.core.lamps import LAMPS  # noqa: E402
from lampcap.core.pipeline import capture  # noqa: E402
from lampcap.core.reconstruct.perspective import HEAD_TO_ANKLE_FRACTION  # noqa: E402
from lampcap.core.settings import Settings  # noqa: E402
from lampcap.core.synth import bvh, footage, footage_takes, simultaneous  # noqa: E402

CACHE = ROOT / "bench" / "tmp" / "simultaneous"
JACKS = ("13_29.bvh", footage_takes.Section(0.1, 4.45))
CIRCLES = ("13_29.bvh", footage_takes.Section(12.0, 14.6))
SQUAT = ("13_29.bvh", footage_takes.Section(31.7, 35.4))
TWIST = ("13_29.bvh", footage_takes.Section(4.3, 7.9))
THREE = ("front", "left", "right")
TWO = ("front", "left")
GOALS = {"sync": 0.1, "rms": 0.5, "joint": 1.0, "bone": 1.0, "p95": 4.0}


@dataclass(frozen=True)
class Take:
    """One simultaneous capture of the set."""

    name: str
    source: tuple
    views: tuple[str, ...]
    size: tuple[int, int]
    seed: int
    calibration: bool = True

    def stamp(self, generator: str) -> str:
        text = json.dumps({**asdict(self), "generator": generator}, sort_keys=True, default=str)
        return hashlib.sha1(text.encode()).hexdigest()[:12]


TAKES = (
    Take("jacks3_320", JACKS, THREE, (320, 240), 31),
    Take("jacks2_640", JACKS, TWO, (640, 360), 32),
    Take("circles3_1280", CIRCLES, THREE, (1280, 720), 33, False),
    Take("squat2_320", SQUAT, TWO, (320, 240), 34, False),
    Take("twist3_1080", TWIST, THREE, (1920, 1080), 35),
)


def make(take: Take) -> Path:
    """The folder of the take's videos and truth, rendered unless cached."""
    name, section = take.source

    def render(folder):
        plan = simultaneous.Simultaneous(views=take.views, calibration=take.calibration)
        simultaneous.make_simultaneous_takes(
            bvh.read_bvh(find_mocap(name, list(MOCAP_DIRS))), section, folder, footage.Footage(),
            plan, size=take.size, seed=take.seed)

    return rendered(CACHE / take.name, take.stamp(generator_digest()), render, name=take.name)


def given_height(truth: dict) -> float:
    """The height a performer would give: the front's first frame's head-to-ankles span (the
    standing base pose) over HEAD_TO_ANKLE_FRACTION, as lampcap reads Settings.subject_height."""
    first = truth["joints_front"][0]
    span = first[LAMPS.index("head"), 2] - first[[LAMPS.index("ankle.R"),
                                                 LAMPS.index("ankle.L")], 2].mean()
    return float(span / HEAD_TO_ANKLE_FRACTION)


def given_fov(truth: dict) -> float:
    """The field of view a user would give (Settings.fov_deg): the front phone's vertical one
    to the nearest 5 degrees, a spec sheet's figure; each side phone has its own."""
    return float(5 * np.round(truth["camera_front"][9] / 5))


def rigid(a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Rotation R and translation t with a @ R.T + t nearest b (Kabsch; points (N, 3))."""
    ok = np.isfinite(a).all(-1) & np.isfinite(b).all(-1)
    ma, mb = a[ok].mean(0), b[ok].mean(0)
    u, _, vt = np.linalg.svd((a[ok] - ma).T @ (b[ok] - mb))
    d = np.sign(np.linalg.det(vt.T @ u.T))
    R = vt.T @ np.diag([1, 1, d]) @ u.T
    return R, mb - ma @ R.T


def measure(take: Take) -> dict:
    """Capture one take and score it against its truth."""
    folder = make(take)
    truth = dict(np.load(folder / "truth.npz"))
    paths = {v: str(folder / f"{v}.mp4") if v in take.views else None for v in THREE}
    settings = Settings(mode="simultaneous", subject_height=given_height(truth),
                        fov_deg=given_fov(truth))
    started = time.perf_counter()
    result = capture(paths["front"], paths["left"], paths["right"], settings)
    seconds = time.perf_counter() - started
    sync = []
    for v in take.views[1:]:
        true = truth[f"side_frame_{v}"]
        solved = np.asarray(result.report["sync_side_frames"][v])
        n = min(len(true), len(solved))
        filmed = (true[:n] >= 0) & (true[:n] <= len(truth[f"joints_{v}"]) - 1)
        sync.append(float(np.mean(np.abs(solved[:n] - true[:n])[filmed])))
    est, ref = result.joints, truth["joints_front"][:len(result.joints)]
    R, t = rigid(est.reshape(-1, 3), ref.reshape(-1, 3))
    aligned = est @ R.T + t
    joint_cm = 100 * np.linalg.norm(aligned - ref, axis=-1)
    bones = metrics.bone_direction_errors(aligned, ref)
    cams = result.report["cameras"]
    return {"name": take.name, "cameras": len(take.views),
            "size": f"{take.size[0]}x{take.size[1]}", "frames": len(est),
            "offsets_s": [round(float(truth[f"start_s_{v}"]), 3) for v in take.views[1:]],
            "fps": [round(float(truth[f"fps_{v}"]), 3) for v in take.views],
            "sync": max(sync), "rms": max(c["reprojection_rms_px"] for c in cams.values()),
            "rms_240": max(c["reprojection_rms_px"] * 240 / take.size[1] for c in cams.values()),
            "kept": min(c["reprojection_kept_share"] for c in cams.values()),
            "rms_all": max(c["reprojection_rms_all_px"] for c in cams.values()),
            "joint": float(np.nanmedian(joint_cm)), "joint_p95": float(np.nanpercentile(joint_cm, 95)),
            "bone": float(np.nanmedian(bones)), "p95": float(np.nanpercentile(bones, 95)),
            "single": result.report.get("single_view_share", None), "seconds": seconds}


def table(rows: list[dict]) -> str:
    """The Markdown table of the results, goals marked."""
    lines = ["| capture | cameras | size | offsets s | fps | sync err (frames) | reproj RMS px "
             "(at 240 rows), share kept | RMS of all measured px | joint err median / p95 cm "
             "| bone median deg | bone p95 deg |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        lines.append(f"| {r['name']} | {r['cameras']} | {r['size']} | {r['offsets_s']} | "
                     f"{r['fps']} | {r['sync']:.3f} | {r['rms']:.2f} ({r['rms_240']:.2f}), "
                     f"{100 * r['kept']:.1f}% | {r['rms_all']:.2f} | "
                     f"{r['joint']:.2f} / {r['joint_p95']:.2f} | {r['bone']:.2f} | "
                     f"{r['p95']:.2f} |")
    return "\n".join(lines)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--takes", nargs="*", help="capture names (default all)")
    parser.add_argument("--no-write", action="store_true", help="print only")
    args = parser.parse_args(argv)
    chosen = [t for t in TAKES if not args.takes or t.name in args.takes]
    rows = []
    for take in chosen:
        rows.append(measure(take))
        print(json.dumps({k: (round(v, 4) if isinstance(v, float) else v)
                          for k, v in rows[-1].items()}), flush=True)
    text = table(rows)
    print(text)
    if not args.no_write:
        doc = ROOT / "docs" / "SIMULTANEOUS.md"
        old = doc.read_text() if doc.exists() else ""
        marker = "<!-- bench table -->"
        head = old.split(marker)[0] if marker in old else old
        doc.write_text(head + marker + "\n" + text + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
