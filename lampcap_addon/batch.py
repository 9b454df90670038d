"""Capture three takes headless and save the keyed armature as a .blend file.

    blender -b -P lampcap_addon/batch.py -- --front F --left L --right R --out OUT.blend \\
        [--export FILE.fbx|.glb|.gltf|.bvh ...] [--tracks FILE.csv] [--joints FILE.csv] \\
        [--report FILE.json] [--palette FILE.json] [--height METRES] [--overlay DIR]

or the same with ``python lampcap_addon/batch.py ...`` where the ``bpy`` module is installed
(arguments after ``--`` if present, else all of them). Exit status 0 on success; 1 if the capture
fails (one line on stderr says what to fix), 2 for bad arguments; no .blend is written then.
"""
from __future__ import annotations

import argparse
import contextlib
import importlib
import importlib.util
import io
import os
import sys
import tempfile

EXPORT_EXTENSIONS = (".fbx", ".glb", ".gltf", ".bvh")


def _package():
    """The lampcap root package: the one this module belongs to, else the repository loaded
    as ``lampcap`` (the way tools/package.py does; this file cannot rely on tools/)."""
    if __package__:
        return importlib.import_module(__package__.rpartition(".")[0])
    if "lampcap" in sys.modules:
        return sys.modules["lampcap"]
    root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
    spec = importlib.util.spec_from_file_location(
        "lampcap", os.path.join(root, "__init__.py"), submodule_search_locations=[root])
    module = importlib.util.module_from_spec(spec)
    sys.modules["lampcap"] = module
    spec.loader.exec_module(module)
    return module


class ArgumentError(Exception):
    """A command-line argument is missing or wrong."""


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, no usage dump
        raise ArgumentError(message)


def parse_args(argv: list[str]) -> argparse.Namespace:
    """Parse and check the batch arguments (see the module docstring)."""
    parser = _Parser(prog="lampcap batch", description=__doc__.split("\n\n")[0])
    parser.add_argument("--front", required=True, help="video of the front take")
    parser.add_argument("--left", help="video of the left-side take (not needed with --mode "
                        "front_only)")
    parser.add_argument("--right", help="video of the right-side take (not needed with --mode "
                        "front_only)")
    parser.add_argument("--mode", default="fused", choices=("fused", "paper", "front_only"),
                        help="how 3D is solved (default fused: depth from the side takes)")
    parser.add_argument("--fov", type=float, default=40.0,
                        help="the camera's vertical field of view in degrees (default 40)")
    parser.add_argument("--smoothing", type=float, default=6.0, metavar="HZ",
                        help="low-pass cut-off on the joints in Hz, 0 for none (default 6; the "
                             "paper mode never smooths)")
    parser.add_argument("--base-frame", type=int, default=0, metavar="N",
                        help="the front frame that shows the calibration pose (default 0)")
    parser.add_argument("--plots", metavar="DIR", help="write the paper's figures as PNG files")
    parser.add_argument("--out", required=True, help="the .blend file to write")
    parser.add_argument("--export", action="append", default=[], metavar="FILE",
                        help="also export to FILE (.fbx, .glb, .gltf or .bvh); repeatable")
    parser.add_argument("--tracks", help="write the lamp tracks as CSV")
    parser.add_argument("--joints", help="write the 3D joints as CSV")
    parser.add_argument("--report", help="write the capture report as JSON")
    parser.add_argument("--overlay", metavar="DIR",
                        help="write a video per take with the tracked lamps drawn over it "
                             "(DIR/front_overlay.mp4, ...)")
    parser.add_argument("--palette", default="", help="JSON palette: lamp name -> hue degrees")
    parser.add_argument("--height", type=float, default=1.70,
                        help="the performer's height in metres (default 1.70)")
    args = parser.parse_args(argv)
    if os.path.splitext(args.out)[1].lower() != ".blend":
        raise ArgumentError(f"--out {args.out}: the output must be a .blend file")
    for path in args.export:
        if os.path.splitext(path)[1].lower() not in EXPORT_EXTENSIONS:
            raise ArgumentError(f"--export {path}: use one of {', '.join(EXPORT_EXTENSIONS)}")
    return args


def script_args(argv: list[str]) -> list[str]:
    """The script's own arguments: those after ``--`` if present, else all but the program."""
    return argv[argv.index("--") + 1:] if "--" in argv else argv[1:]


def run(args: argparse.Namespace) -> str:
    """Capture, build the scene, write every requested file (the .blend last); return a
    summary line. Raises LampcapError with a message saying what to fix."""
    import bpy

    lampcap = _package()
    pipeline = importlib.import_module(lampcap.__name__ + ".core.pipeline")
    outputs = importlib.import_module(lampcap.__name__ + ".core.outputs")
    inputs, scene, export = (importlib.import_module(f"{lampcap.__name__}.lampcap_addon.{m}")
                             for m in ("inputs", "scene", "export"))

    settings = inputs.make_settings(args.height, args.palette, mode=args.mode, fov_deg=args.fov,
                                    smoothing_hz=args.smoothing or None, base_frame=args.base_frame)
    capture = pipeline.capture(args.front, args.left, args.right, settings, progress=None)
    if not bpy.data.filepath:  # no .blend opened: start from an empty scene, not the cube
        bpy.ops.wm.read_factory_settings(use_empty=True)
    applied = scene.apply_capture(bpy.context, capture)
    written = []
    for path in args.export:
        os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
        with contextlib.redirect_stdout(io.StringIO()):  # Blender's exporters chatter
            written.append(export.export_armature(bpy.context, applied.armature, path))
    for path, writer in ((args.tracks, outputs.write_tracks_csv),
                         (args.joints, outputs.write_joints_csv),
                         (args.report, outputs.write_report_json)):
        if path:
            writer(capture, path)
            written.append(path)
    if args.overlay:
        overlay = importlib.import_module(lampcap.__name__ + ".core.overlay")
        written.extend(overlay.write_overlays(capture.tracks, args.overlay))
    if args.plots:
        plots = importlib.import_module(lampcap.__name__ + ".core.plots")
        written.extend(plots.write_plots(capture, args.plots, settings))
    out = os.path.abspath(args.out)
    os.makedirs(os.path.dirname(out), exist_ok=True)
    # Saved beside the target, then moved over it: an existing file is replaced whole, and
    # Blender leaves no OUT.blend1 backup behind.
    saving = out + ".saving.blend"
    result = bpy.ops.wm.save_as_mainfile(filepath=saving, check_existing=False)
    if 'FINISHED' not in result or not os.path.exists(saving):
        raise lampcap.core.errors.LampcapError(f"{out}: Blender could not save the file")
    os.replace(saving, out)
    for warning in capture.warnings:
        print(f"lampcap: warning: {warning}")
    return (f"lampcap: {capture.name}: {capture.frame_count} frames at {capture.fps:g} fps "
            f"keyed into {applied.action.name} on {applied.armature.name} "
            f"(frames {applied.frame_start}-{applied.frame_end}) -> {out}"
            + "".join(f"\nlampcap: wrote {p}" for p in written))


class _HeldStderr:
    """Holds what is written to the process's stderr (file descriptor 2) during a block.

    Native libraries write there behind Python's back: FFmpeg inside OpenCV says "moov atom not
    found" about a file that is not a video, before lampcap's own error. The batch script
    promises exactly one line on stderr when a capture fails, so main() drops what was held
    then, and passes it on otherwise.
    """

    def __init__(self):
        self.text = ""

    def __enter__(self):
        sys.stderr.flush()
        self._held = tempfile.TemporaryFile()
        self._saved = os.dup(2)
        os.dup2(self._held.fileno(), 2)
        return self

    def __exit__(self, *exc):
        sys.stderr.flush()
        os.dup2(self._saved, 2)
        os.close(self._saved)
        self._held.seek(0)
        self.text = self._held.read().decode(errors="replace")
        self._held.close()
        return False


def main(argv: list[str] | None = None) -> int:
    """Run the batch capture on a full command line `argv` (default: sys.argv: the program,
    then its arguments, or Blender's own before ``--``); return the exit status."""
    try:
        args = parse_args(script_args(sys.argv if argv is None else argv))
    except ArgumentError as e:
        print(f"lampcap: error: {e} (see --help)", file=sys.stderr)
        return 2
    errors = importlib.import_module(_package().__name__ + ".core.errors")
    held = _HeldStderr()
    try:
        with held:
            summary = run(args)
    except errors.LampcapError as e:
        print(f"lampcap: error: {' '.join(str(e).split())}", file=sys.stderr)
        return 1
    except BaseException:
        sys.stderr.write(held.text)  # a bug, not a bad input: show everything
        raise
    sys.stderr.write(held.text)
    print(summary)
    return 0


def exit_process(status: int) -> None:
    """End the process with `status`.

    The bpy *module* of Blender 4.2 and 4.5 can fail in its own C++ teardown after Python has
    finished: 4.2 crashes (SIGSEGV: a space type frees a Python class after the interpreter is
    gone, once the glTF exporter has run), 4.5 may hang (its delayed-close thread deadlocks in a
    static destructor). Everything lampcap writes is written and flushed by then, so there the
    process ends without that teardown (os._exit). The Blender program and bpy 5.0 exit normally.
    """
    bpy = sys.modules.get("bpy")
    if bpy is not None and not bpy.app.binary_path and bpy.app.version < (5, 0, 0):
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(status)
    sys.exit(status)


if __name__ == "__main__":
    # `python lampcap_addon/batch.py` puts this folder first on sys.path, where its modules
    # (keys, scene, export...) could shadow top-level ones: the package is loaded by path instead.
    here = os.path.dirname(os.path.abspath(__file__))
    if sys.path and os.path.abspath(sys.path[0] or ".") == here:
        sys.path.pop(0)
    exit_process(main())
