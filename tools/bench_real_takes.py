"""Benchmark lampcap on takes as hard as footage: a fair yardstick (issue 13).

    .venv/bin/python tools/bench_real_takes.py                 # the hard set -> docs/REAL_TAKES.md
    .venv/bin/python tools/bench_real_takes.py --quick         # four small takes, printed only
    .venv/bin/python tools/bench_real_takes.py --takes jacks_diff_natural_640 --no-write

Each capture of the hard set is three takes rendered by core.synth.footage_takes from real motion
capture (CMU 13_29 and 131_01, the whole trials: see --mocap) with every knob of issue 13's item
6 drawn from its seed: lamps at joint centres hidden by any body part, their own limb's included;
natural first poses straight from the mocap, or the calibration pose held imperfectly; three
different trials of the motion (their own cycles, pace, a cycle more) or one performance
time-warped; cameras pitched, rolled, off 90 degrees, at their own height and distance; the
performer turned and moved between takes; lamps of unequal brightness off their palette hue; a
dim room; motion blur; H.264 at crf 28-34 (x264 veryfast); a white balance per take; 4:3 and
16:9 frames from 320x240 to 1920x1080. Takes are rendered once into bench/tmp/real_takes
(git-ignored) and reused while their recipe and core/synth are unchanged.

Each capture runs lampcap_addon/batch.py's path, core.pipeline.capture with the batch script's
default settings (fused mode, 40 degree field of view, 6 Hz smoothing, base frame 0) and the
performer's height. Recorded per capture:

- refused or not, the message, and the seconds until it returned or failed;
- per view, core.metrics.track_scores as tools/bench_tracking.py uses it (2 px at 240 rows,
  scaled with the height): identity accuracy (reported visible lamp-frames on their own lamp),
  swaps, recall (visible lamp-frames found on their own lamp);
- bone-direction error (core.metrics.bone_direction_errors) of the fused joints against the
  front take's true lamps, median and 95th percentile over every bone and front frame; "world"
  compares in the world (Z up), "camera" in the front camera's own frame (its pitch and roll
  taken out: what is left if the camera's tilt were known);
- the ideal fusion's error on the same capture (core.synth.ideal: the front's true projections
  with 0.15 px noise per axis at 240 rows, the true camera, true base sizes, each segment's true
  depth sign), printed beside the result;
- per view, report.json's doubtful stretches against the lamp-frames off their lamp
  (tools/doubt_tables.py: the share flagged, precision, recall);
- the sync error: front frames whose matched side frame is off the true one (the same phase of
  the matching cycle for different performances), median and 95th percentile after the lead-in.
"""
from __future__ import annotations

import argparse
import hashlib
import json
import os
import platform
import sys
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import cv2
import numpy as np

from doubt_tables import capture_doubt_table, doubt_of
from package import ROOT, load_lampcap

load_lampcap()
from lampcap.core import metrics  # noqa: E402
from lampcap.core.errors import LampcapError  # noqa: E402
from lampcap.core.lamps import VIEWS  # noqa: E402
from lampcap.core.files.video import read_info  # noqa: E402
from lampcap.core.pipeline import capture  # noqa: E402
from lampcap.core.tracking.views import track_take  # noqa: E402
from lampcap.core.settings import Settings  # noqa: E402
from lampcap.core.synth import bvh, footage, footage_takes, ideal, takes  # noqa: E402

CACHE = ROOT / "bench" / "tmp" / "real_takes"
#: Where the whole CMU trials are looked for, after --mocap (cgspeed's BVH conversions of
#: mocap.cs.cmu.edu trials 13_29 and 131_01).
MOCAP_DIRS = (ROOT / "sample_blend" / "mocap", Path("/work/shared/mocap"))
#: Identity tolerance at 240 rows (scaled with the frame height), as tools/bench_tracking.py.
RADIUS_PX = 2.0
#: The ideal fusion's centroid noise per axis at 240 rows (scaled with the height): about
#: lampcap's centroid RMSE on the plain set (0.18 px at 320x240, 0.72 px at 1080p; TRACKING.md).
IDEAL_NOISE_PX = 0.15

#: Stretches of the recordings: (file, section). Arm circles: the wrists' height marks cycles.
JACKS = ("13_29.bvh", footage_takes.Section(0.1, 4.45))
CIRCLES = ("13_29.bvh", footage_takes.Section(9.4, 16.0, ("wrist.R", "wrist.L"), 2))
CIRCLES_SHORT = ("13_29.bvh", footage_takes.Section(12.0, 14.6))
TWIST = ("13_29.bvh", footage_takes.Section(4.3, 7.9))
SQUAT = ("13_29.bvh", footage_takes.Section(31.7, 35.4))
WALK = ("131_01.bvh", footage_takes.Section(3.9, 6.3))


@dataclass(frozen=True)
class HardTake:
    """The recipe of one capture of the hard set."""

    name: str
    what: str
    source: tuple[str, footage_takes.Section]
    recipe: footage.Footage
    size: tuple[int, int] = (640, 360)
    fps: float = 30.0
    seed: int = 1

    @property
    def different(self) -> bool:
        return self.recipe.performances == "different"

    def stamp(self, generator: str) -> str:
        """A digest of the recipe and the generator's code: cached takes are remade when
        either changes."""
        text = json.dumps({**asdict(self), "generator": generator}, sort_keys=True, default=str)
        return hashlib.sha1(text.encode()).hexdigest()[:12]


def _recipe(performances: str, first_pose: str, **options) -> footage.Footage:
    return footage.Footage(performances=performances, first_pose=first_pose, **options)


TAKES: tuple[HardTake, ...] = (
    HardTake("jacks_single_calib_320", "jumping jacks, one performance, calibration pose",
             JACKS, _recipe("single", "calibration"), (320, 240), seed=11),
    HardTake("jacks_diff_natural_640", "jumping jacks, three trials (1-2 cycles), starting "
             "between two jacks (arms hanging, hands by the hips)", JACKS,
             _recipe("different", "natural", cycles=1, start_phase=0.25), (640, 360), seed=12),
    HardTake("jacks_diff_calib_1280", "jumping jacks, three trials, calibration pose",
             JACKS, _recipe("different", "calibration", cycles=1), (1280, 720), seed=13),
    HardTake("circles_diff_natural_320", "arm circles, three trials (2-3 cycles), natural start",
             CIRCLES, _recipe("different", "natural", cycles=2), (320, 240), seed=14),
    HardTake("circles_diff_calib_640", "arm circles, three trials, calibration pose",
             CIRCLES, _recipe("different", "calibration", cycles=2), (640, 360), seed=15),
    HardTake("circles_single_natural_1080", "big arm circles, one performance, natural, 1080p",
             CIRCLES_SHORT, _recipe("single", "natural"), (1920, 1080), seed=16),
    HardTake("walk_single_natural_640", "walking toward the front camera from mid-stride; "
             "each take fades in from black", WALK,
             _recipe("single", "natural", fade_in_s=(0.3, 0.6)), (640, 360), seed=17),
    HardTake("twist_single_calib_640", "side twists (arms cross the body), calibration pose",
             TWIST, _recipe("single", "calibration"), (640, 360), seed=18),
    HardTake("squat_single_natural_320", "squats, natural start", SQUAT,
             _recipe("single", "natural"), (320, 240), seed=19),
)
#: --quick: one capture per kind, small frames.
QUICK = ("jacks_single_calib_320", "circles_diff_natural_320", "squat_single_natural_320",
         "jacks_diff_natural_640")


def generator_digest() -> str:
    """A digest of core/synth's code (the renderer the takes come from)."""
    h = hashlib.sha1()
    for path in sorted((ROOT / "core" / "synth").glob("*.py")):
        h.update(path.read_bytes())
    return h.hexdigest()[:12]


def find_mocap(name: str, dirs: list[Path]) -> Path:
    """The first `name` in `dirs` (FileNotFoundError saying where it looked and where to get it)."""
    for folder in dirs:
        if (folder / name).exists():
            return folder / name
    raise FileNotFoundError(
        f"{name} not found in {', '.join(str(d) for d in dirs)}: the hard set uses the whole CMU "
        "trials 13_29 and 131_01 (cgspeed's BVH conversions of mocap.cs.cmu.edu); give their "
        "folder with --mocap")


def rendered(folder: Path, digest: str, render, **about) -> Path:
    """`folder`, after render(folder) unless its recipe.json holds this stamp already (then the
    takes there are reused); the stamp and `about` are written once rendered."""
    stamp = folder / "recipe.json"
    if stamp.exists() and json.loads(stamp.read_text()).get("stamp") == digest:
        return folder
    render(folder)
    stamp.write_text(json.dumps({"stamp": digest, **about}, indent=1))
    return folder


def make_take(take: HardTake, dirs: list[Path], cache: Path = CACHE) -> Path:
    """The folder of `take`'s videos and truth, rendered unless cached with the same stamp."""
    name, section = take.source

    def render(folder):
        footage_takes.make_footage_takes(
            bvh.read_bvh(find_mocap(name, dirs)), section, folder, take.recipe, size=take.size,
            fps=take.fps, seed=take.seed,
            source=f"CMU {name} {section.start_s}-{section.end_s} s: {take.what}")

    return rendered(cache / take.name, take.stamp(generator_digest()), render, name=take.name,
                    what=take.what)


# --- measuring ------------------------------------------------------------------------------

@dataclass
class Result:
    """What one capture gave."""

    take: HardTake
    seconds: float
    refused: str = ""
    per_view: dict[str, metrics.TrackScores] = field(default_factory=dict)
    errors: np.ndarray | None = None          # (F, 13) world bone-direction errors, degrees
    camera_errors: np.ndarray | None = None   # the same in the front camera's frame
    ideal_errors: np.ndarray | None = None
    sync: dict[str, np.ndarray] = field(default_factory=dict)   # per side view: frame errors
    #: per view, how well report.json's doubtful stretches cover the wrong lamp-frames
    doubt: dict[str, metrics.DoubtScores] = field(default_factory=dict)
    stretches: dict[str, int] = field(default_factory=dict)
    #: a refused capture's views, each tracked on its own: scores, or the message refusing it
    alone: dict[str, metrics.TrackScores | str] = field(default_factory=dict)


def camera_frame(camera) -> np.ndarray:
    """(3, 3) rows: the front camera's right, forward and up in world coordinates (the frame a
    method that takes the camera as level and square to the performer reconstructs in)."""
    return np.stack([camera.R[0], camera.R[2], -camera.R[1]])


def scores(track, truth: takes.Truth, view: str) -> metrics.TrackScores:
    """core.metrics.track_scores of one view's track against its truth."""
    vt = truth.views[view]
    n = min(len(vt.xy), len(track.xy))
    return metrics.track_scores(track.xy[:n], track.state[:n], vt.xy[:n], vt.visible[:n],
                                RADIUS_PX * truth.height / 240.0)


def track_alone(path: str, view: str, truth: takes.Truth,
                settings: Settings) -> metrics.TrackScores | str:
    """One view tracked on its own (core.tracking.views.track_take, as a capture tracks it): its
    scores, or the message it is refused with."""
    try:
        track, _ = track_take(read_info(path), view, settings)
    except LampcapError as error:
        return str(error)
    return scores(track, truth, view)


def run_capture(take: HardTake, folder: Path) -> Result:
    """Capture one set of takes as the batch script does, and score it against the truth."""
    truth = takes.load_truth(folder / "truth.npz")
    with np.load(folder / "truth.npz") as z:
        height_m = float(z["subject_height_m"])
    paths = [str(folder / truth.views[v].video) for v in VIEWS]
    settings = Settings(subject_height=round(height_m, 2))
    front = truth.views["front"]
    noise = IDEAL_NOISE_PX * truth.height / 240.0
    best = ideal.ideal_fusion(front.camera, front.xy, truth.joints, noise,
                              np.random.default_rng(take.seed))
    started = time.perf_counter()
    try:
        result = capture(*paths, settings)
    except LampcapError as error:
        out = Result(take, time.perf_counter() - started, refused=str(error))
        out.ideal_errors = metrics.bone_direction_errors(best, truth.joints)
        out.alone = {view: track_alone(paths[k], view, truth, settings)
                     for k, view in enumerate(VIEWS)}
        return out
    out = Result(take, time.perf_counter() - started)
    out.ideal_errors = metrics.bone_direction_errors(best, truth.joints)
    for view in VIEWS:
        out.per_view[view] = scores(result.tracks[view], truth, view)
        track, vt = result.tracks[view], truth.views[view]
        out.doubt[view] = doubt_of(track.xy, track.state, vt.xy, vt.visible,
                                   RADIUS_PX * truth.height / 240.0,
                                   result.report["doubtful"][view], view)
        out.stretches[view] = len(result.report["doubtful"][view])
    out.errors = metrics.bone_direction_errors(result.joints, truth.joints)
    turn = camera_frame(front.camera)
    out.camera_errors = metrics.bone_direction_errors(result.joints, truth.joints @ turn.T)
    moving = np.arange(len(front.perf_time)) >= front.lead_in_frames
    for view in result.sync:
        out.sync[view] = np.abs(result.sync[view] - takes.true_sync(truth, view))[moving]
    return out


# --- reporting ------------------------------------------------------------------------------

def _pct(x: float) -> str:
    return f"{100 * x:.1f}%"


def _stat(errors: np.ndarray | None) -> str:
    if errors is None:
        return "-"
    s = metrics.summary(errors)
    return f"{s['median']:.1f} / {s['p95']:.1f}"


def _views(result: Result, what) -> str:
    """One figure per view; for a refused capture, its views tracked alone in brackets
    ("no" for a view refused on its own too)."""
    if not result.refused:
        return " / ".join(what(result.per_view[v]) for v in VIEWS)
    if not result.alone:
        return "-"
    return "(" + " / ".join("no" if isinstance(result.alone[v], str) else what(result.alone[v])
                            for v in VIEWS) + ")"


def capture_table(results: list[Result]) -> str:
    """Per capture: refused or not, and per view identity, swaps and recall."""
    lines = ["| capture | kind | first pose | size | captured | seconds | identity F / L / R | "
             "swaps F / L / R | recall F / L / R |", "|---|---|---|---|---|---:|---|---|---|"]
    for r in results:
        t = r.take
        lines.append(
            f"| {t.name} | {t.recipe.performances} | {t.recipe.first_pose} | "
            f"{t.size[0]}x{t.size[1]} | {'refused' if r.refused else 'yes'} | {r.seconds:.1f} | "
            f"{_views(r, lambda s: _pct(s.identity_accuracy))} | "
            f"{_views(r, lambda s: str(s.swaps))} | {_views(r, lambda s: _pct(s.recall))} |")
    return "\n".join(lines)


def solve_table(results: list[Result]) -> str:
    """Per capture: bone-direction error (world, camera frame), the ideal, sync error."""
    lines = ["| capture | kind | fused median / p95 (world) | fused median / p95 (camera) | "
             "ideal median / p95 | sync L median / p95 | sync R median / p95 |",
             "|---|---|---|---|---|---|---|"]
    for r in results:
        sync = [(_stat(r.sync[v].astype(float)) if v in r.sync else "-") for v in ("left", "right")]
        lines.append(f"| {r.take.name} | {r.take.recipe.performances} | {_stat(r.errors)} | "
                     f"{_stat(r.camera_errors)} | {_stat(r.ideal_errors)} | {sync[0]} | "
                     f"{sync[1]} |")
    return "\n".join(lines)


def pooled_table(results: list[Result]) -> str:
    """Refusals, and identity, swaps and recall per view over the captures that ran, and the
    errors pooled per kind."""
    lines = ["| captures | refused | view | visible lamp-frames | identity | swaps | recall |",
             "|---|---:|---|---:|---:|---:|---:|"]
    ran = [r for r in results if not r.refused]
    refused = len(results) - len(ran)
    for view in VIEWS:
        for label, group in (("that ran", [r.per_view[view] for r in ran]),
                             ("+ views of refused ones, alone",
                              [r.per_view[view] for r in ran]
                              + [r.alone[view] for r in results
                                 if r.refused and not isinstance(r.alone.get(view, ""), str)])):
            if not group:
                lines.append(f"| {label} | {refused} of {len(results)} | {view} | - | - | - | - |")
                continue
            s = sum(group[1:], group[0])
            lines.append(f"| {label} | {refused} of {len(results)} | {view} | {s.visible} | "
                         f"{_pct(s.identity_accuracy)} | {s.swaps} | {_pct(s.recall)} |")
    lines += ["", "| kind | captures that ran | fused median / p95 (world) | "
              "fused median / p95 (camera) | ideal median / p95 |", "|---|---:|---|---|---|"]
    for kind in ("single", "different"):
        group = [r for r in ran if r.take.recipe.performances == kind]
        if not group:
            lines.append(f"| {kind} | 0 | - | - | - |")
            continue
        pool = {key: np.concatenate([getattr(r, key).ravel() for r in group])
                for key in ("errors", "camera_errors", "ideal_errors")}
        lines.append(f"| {kind} | {len(group)} | {_stat(pool['errors'])} | "
                     f"{_stat(pool['camera_errors'])} | {_stat(pool['ideal_errors'])} |")
    return "\n".join(lines)


def refusal_list(results: list[Result]) -> str:
    """The refusals' messages, one per line, with the views refused when tracked alone."""
    lines = []
    for r in results:
        if r.refused:
            alone = [v for v in VIEWS if isinstance(r.alone.get(v), str)]
            lines.append(f"- `{r.take.name}` ({r.seconds:.1f} s): {r.refused} (tracked alone, "
                         f"refused: {', '.join(alone) or 'none'})")
    return "\n".join(lines) or "- none"


def recipe_table(chosen: list[HardTake], folders: dict[str, Path]) -> str:
    """What was drawn for each capture (from its truth file)."""
    lines = ["| capture | source | frames F / L / R | trials (start-end s, pace, cycles) | "
             "cameras: azimuth / pitch / roll (deg) | crf | first frame hides F / L / R |",
             "|---|---|---|---|---|---|---|"]
    for take in chosen:
        with np.load(folders[take.name] / "truth.npz") as z:
            frames = " / ".join(str(len(z[f"perf_time_{v}"])) for v in VIEWS)
            trials = "; ".join(f"{z[f'trial_{v}'][0]:.2f}-{z[f'trial_{v}'][1]:.2f}, "
                               f"{z[f'trial_{v}'][2]:.2f}x, {int(z[f'trial_{v}'][4])}"
                               for v in VIEWS) if take.different else "one performance"
            angles = "; ".join(" / ".join(f"{a:.1f}" for a in z[f"camera_angles_{v}"])
                               for v in VIEWS)
            crf = " / ".join(str(int(z[f"crf_{v}"])) for v in VIEWS)
            hidden = " / ".join(str(int((~z[f"visible_{v}"][0]).sum())) for v in VIEWS)
        name, section = take.source
        lines.append(f"| {take.name} | {name} {section.start_s}-{section.end_s} s | {frames} | "
                     f"{trials} | {angles} | {crf} | {hidden} |")
    return "\n".join(lines)


def machine() -> str:
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    return (f"{platform.processor() or platform.machine()}, {os.cpu_count()} cores (load "
            f"{load:.1f}), Python {platform.python_version()}, OpenCV {cv2.__version__}")


def write_markdown(path: Path, text: str) -> None:
    """Replace the generated section of the docs page (between the BENCH markers)."""
    start, end = "<!-- BENCH:START -->", "<!-- BENCH:END -->"
    old = path.read_text() if path.exists() else f"# Real takes\n\n{start}\n{end}\n"
    head, _, rest = old.partition(start)
    _, _, tail = rest.partition(end)
    path.write_text(head + f"{start}\n{text}\n{end}" + tail)


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--takes", nargs="*", default=None, help="names of captures to run")
    p.add_argument("--quick", action="store_true", help=f"only {', '.join(QUICK)}")
    p.add_argument("--mocap", type=Path, action="append", default=[],
                   help="folder holding 13_29.bvh and 131_01.bvh (searched before "
                        f"{', '.join(str(d) for d in MOCAP_DIRS)})")
    p.add_argument("--cache", type=Path, default=CACHE, help="where the takes are rendered")
    p.add_argument("--out", type=Path, default=ROOT / "docs" / "REAL_TAKES.md")
    p.add_argument("--no-write", action="store_true", help="print the tables only")
    return p.parse_args(argv)


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    names = args.takes if args.takes is not None else (QUICK if args.quick else None)
    chosen = [t for t in TAKES if names is None or t.name in names]
    dirs = [*args.mocap, *MOCAP_DIRS]
    started = time.perf_counter()
    folders, results, making = {}, [], 0.0
    for take in chosen:
        t0 = time.perf_counter()
        folders[take.name] = make_take(take, dirs, args.cache)
        t1 = time.perf_counter()
        making += t1 - t0
        results.append(run_capture(take, folders[take.name]))
        status = f"refused: {results[-1].refused}" if results[-1].refused else "captured"
        print(f"{take.name}: made in {t1 - t0:.0f} s, {status} in {results[-1].seconds:.1f} s",
              file=sys.stderr, flush=True)
    seconds = time.perf_counter() - started
    doubts = [(r.take.name, r.stretches, r.doubt) for r in results if not r.refused]
    command = "tools/bench_real_takes.py" + (" --quick" if args.quick else "")
    text = (f"Measured on {machine()} with `.venv/bin/python {command}` in {seconds:.0f} s "
            f"(rendering {making:.0f} s of it; takes cached in bench/tmp/real_takes are not "
            f"rendered again), {time.strftime('%Y-%m-%d')}.\n\n"
            f"### What each capture drew\n\n{recipe_table(chosen, folders)}\n\n"
            f"### Refused or captured, and identity per view\n\n{capture_table(results)}\n\n"
            f"Refusals:\n\n{refusal_list(results)}\n\n"
            f"### Doubtful stretches against the truth\n\n{capture_doubt_table(doubts)}\n\n"
            f"### 3D and sync\n\n{solve_table(results)}\n\n"
            f"### Pooled\n\n{pooled_table(results)}")
    print(text)
    if not args.no_write and names is None:
        write_markdown(args.out, text)
        print(f"wrote {args.out}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
