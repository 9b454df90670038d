"""Capture three takes headless and save the keyed armature as a .blend file.

    blender -b -P lampcap_addon/batch.py -- --front F --left L --right R --out OUT.blend \\
        [--export FILE.fbx|.glb|.gltf|.bvh ...] [--tracks FILE.csv] [--joints FILE.csv] \\
        [--report FILE.json] [--palette FILE.json] [--height METRES] [--overlay DIR] \\
        [--mode fused|paper|front_only] [--fov DEGREES] [--smoothing HZ] [--base-frame N] \\
        [--plots DIR] [--no-ground-contact] [--contact-speed M_PER_S] \\
        [--engine unity|unreal|godot] [--bvh-y-up] [--in-place]

or the same with ``python lampcap_addon/batch.py ...`` where the ``bpy`` module is installed
(arguments after ``--`` if present, else all of them). Exit status 0 on success; 1 if the capture
fails or an output cannot be written (one line on stderr says what to fix), 2 for bad arguments,
130 when cancelled with Ctrl+C, 143 when ended by SIGTERM (as `timeout` or a job queue sends it).
Every output's folder is checked before tracking starts; a run
that does not succeed writes no file at all (core.files.staging).
"""
from __future__ import annotations

import argparse
import contextlib
import functools
import importlib
import importlib.util
import os
import signal
import sys
import threading

EXPORT_EXTENSIONS = (".fbx", ".glb", ".gltf", ".bvh")

#: The exit status of a run cancelled with Ctrl+C (SIGINT), as shells report one.
CANCELLED = 130
#: The exit status of a run ended by SIGTERM, as shells report one (128 + 15).
TERMINATED = 128 + signal.SIGTERM

#: The .blend is saved beside its target as OUT.blend + this, since Blender remaps relative
#: paths to the folder it saves in; saved under a new name, it leaves no OUT.blend1 backup.
_SAVING_SUFFIX = ".saving.blend"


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


def _module(name: str):
    """lampcap's module `name` ("core.pipeline", "lampcap_addon.capture_scene", ...)."""
    return importlib.import_module(f"{_package().__name__}.{name}")


class ArgumentError(Exception):
    """A command-line argument is missing or wrong."""


class _Parser(argparse.ArgumentParser):
    def error(self, message):  # one line, no usage dump
        raise ArgumentError(message)


def parse_args(argv: list[str]) -> argparse.Namespace:
    """Parse and check the batch arguments (see the module docstring); the defaults are core
    Settings' own (core.settings.DEFAULTS)."""
    settings = _module("core.settings")
    defaults = settings.DEFAULTS
    parser = _Parser(prog="lampcap batch", description=__doc__.split("\n\n")[0])
    parser.add_argument("--front", required=True, metavar="F", help="video of the front take")
    parser.add_argument("--left", metavar="L", help="video of the left-side take (not needed "
                        "with --mode front_only)")
    parser.add_argument("--right", metavar="R", help="video of the right-side take (not needed "
                        "with --mode front_only)")
    parser.add_argument("--mode", default=defaults.mode, choices=settings.MODES,
                        help=f"how 3D is solved (default {defaults.mode}: depth from the side "
                             "takes)")
    parser.add_argument("--fov", type=float, default=defaults.fov_deg, metavar="DEGREES",
                        help="the camera's vertical field of view in degrees (default "
                             f"{defaults.fov_deg:g})")
    parser.add_argument("--smoothing", type=float, default=defaults.smoothing_hz, metavar="HZ",
                        help="low-pass cut-off on the joints in Hz, 0 for none (default "
                             f"{defaults.smoothing_hz:g}; the paper mode never smooths)")
    parser.add_argument("--base-frame", type=int, default=defaults.base_frame, metavar="N",
                        help="the front frame that shows the calibration pose (default "
                             f"{defaults.base_frame})")
    parser.add_argument("--no-ground-contact", dest="ground_contact", action="store_false",
                        default=defaults.ground_contact,
                        help="keep the joints as solved: do not pin planted feet or move the "
                             "floor to z=0")
    parser.add_argument("--contact-speed", type=float, default=defaults.contact_speed,
                        metavar="M_PER_S", help="an ankle slower than this, near the floor, is "
                        f"planted (default {defaults.contact_speed:g} m/s)")
    parser.add_argument("--plots", metavar="DIR", help="write the paper's figures as PNG files")
    parser.add_argument("--out", required=True, metavar="OUT.blend",
                        help="the .blend file to write")
    parser.add_argument("--export", action="append", default=[], metavar="FILE",
                        help="also export to FILE (.fbx, .glb, .gltf or .bvh); repeatable")
    parser.add_argument("--engine", choices=("unity", "unreal", "godot"),
                        help="write every --export for this game engine: its axes, scale, bone "
                             "names and root (unity, unreal: .fbx; godot: .glb/.gltf; a .bvh "
                             "stays plain)")
    parser.add_argument("--bvh-y-up", action="store_true",
                        help="write a .bvh --export Y up, as most BVH tools assume")
    parser.add_argument("--in-place", action="store_true",
                        help="write every --export on the spot: the root's travel over the "
                             "floor taken out, its height kept (game engines' in-place clips)")
    parser.add_argument("--tracks", metavar="FILE.csv", help="write the lamp tracks as CSV")
    parser.add_argument("--joints", metavar="FILE.csv", help="write the 3D joints as CSV")
    parser.add_argument("--report", metavar="FILE.json", help="write the capture report as JSON")
    parser.add_argument("--overlay", metavar="DIR",
                        help="write a video per take with the tracked lamps drawn over it "
                             "(DIR/front_overlay.mp4, ...)")
    parser.add_argument("--palette", default="", metavar="FILE.json",
                        help="JSON palette: lamp name -> hue degrees")
    parser.add_argument("--height", type=float, default=defaults.subject_height,
                        metavar="METRES", help="the performer's height in metres (default "
                                               f"{defaults.subject_height:.2f})")
    args = parser.parse_args(argv)
    if os.path.splitext(args.out)[1].lower() != ".blend":
        raise ArgumentError(f"--out {args.out}: the output must be a .blend file")
    for path in args.export:
        ext = os.path.splitext(path)[1].lower()
        if ext not in EXPORT_EXTENSIONS:
            raise ArgumentError(f"--export {path}: use one of {', '.join(EXPORT_EXTENSIONS)}")
        if args.engine and ext != ".bvh" and ext not in _engine_formats(args.engine):
            raise ArgumentError(f"--export {path}: --engine {args.engine} writes "
                                f"{' or '.join(_engine_formats(args.engine))} (or .bvh)")
    return args


def _engine_formats(engine: str) -> list[str]:
    """The export formats of an engine preset (presets/engines/ENGINE.json)."""
    import json

    here = os.path.dirname(os.path.abspath(__file__))
    with open(os.path.join(here, "presets", "engines", f"{engine}.json"), encoding="utf-8") as f:
        return json.load(f)["formats"]


def script_args(argv: list[str]) -> list[str]:
    """The script's own arguments: those after ``--`` if present, else all but the program."""
    return argv[argv.index("--") + 1:] if "--" in argv else argv[1:]


def _staged(option: str, path: str, stage) -> str:
    """stage(path): where a Staging (core.files.staging) has the output `path`, given with
    `option`, written until it commits; what is in its way as a LampcapError naming them."""
    try:
        return stage(path)
    except IsADirectoryError as e:
        raise _error(f"{option} {path}: is a folder; give a file name") from e
    except (FileExistsError, NotADirectoryError) as e:
        raise _error(f"{option} {path}: {e.filename} is a file, not a folder") from e
    except OSError as e:
        raise _error(f"{option} {path}: cannot write there ({_describe(e)})") from e


def _describe(error: BaseException) -> str:
    """Why writing failed, in a few words (core.files.staging.describe)."""
    return _module("core.files.staging").describe(error)


def _error(message: str) -> Exception:
    """A LampcapError with `message` (the package is loaded on first use)."""
    return _module("core.errors").LampcapError(message)


@contextlib.contextmanager
def _writing(option: str, path: str):
    """Report an OSError or RuntimeError (Blender's) while writing `path` as a LampcapError."""
    try:
        yield
    except (OSError, RuntimeError) as e:
        raise _error(f"{option} {path}: cannot write it ({_describe(e)})") from e


def _unused_takes(args: argparse.Namespace) -> list[str]:
    """A warning if side takes are given to the front-only mode, which does not use them."""
    given = [option for option in ("--left", "--right") if getattr(args, option[2:])]
    if args.mode != "front_only" or not given:
        return []
    return [f"{' and '.join(given)} not used: the front_only mode uses only the front take"]


def _clash(args: argparse.Namespace) -> str | None:
    """An output that is an input, or that another output writes too (core.files.staging's
    path_clash): the .blend, the exports (a .gltf's .bin buffer beside it), the CSV and JSON
    files, the overlay videos; against the takes and the palette."""
    def written(path):
        stem, ext = os.path.splitext(path)
        return [(path, "")] + ([(stem + ".bin", "its buffer")] if ext.lower() == ".gltf" else [])

    outputs = [("--out", args.out, [(args.out, "")])]
    outputs += [(option, getattr(args, option[2:]), [(getattr(args, option[2:]), "")])
                for option in ("--tracks", "--joints", "--report") if getattr(args, option[2:])]
    outputs += [("--export", path, written(path)) for path in args.export]
    if args.overlay:
        outputs.append(("--overlay", args.overlay, [
            (os.path.join(args.overlay, f"{view}_overlay.mp4"), f"the {view} overlay")
            for view in ("front", "left", "right")]))
    inputs = [(f"the --{view} take", getattr(args, view)) for view in ("front", "left", "right")]
    return _module("core.files.staging").path_clash(
        outputs, [*inputs, ("the --palette file", args.palette)])


def _plan(args: argparse.Namespace, outputs) -> list[tuple[str, str, str]]:
    """(option, path, where it is written until `outputs` (a Staging) commits) of every output
    but the .blend, in the order they are written; raises LampcapError naming the first that
    cannot be."""
    files = [("--export", path) for path in args.export] + [
        (option, getattr(args, option[2:])) for option in ("--tracks", "--joints", "--report")]
    folders = [(option, getattr(args, option[2:])) for option in ("--overlay", "--plots")]
    return ([(option, path, _staged(option, path, outputs.file)) for option, path in files
             if path]
            + [(option, path, _staged(option, path, outputs.folder)) for option, path in folders
               if path])


def _export_options(path: str, args: argparse.Namespace) -> dict:
    """export_armature's options for `path`: the engine for its formats (a .bvh stays plain),
    Y up for a .bvh with --bvh-y-up, on the spot with --in-place."""
    bvh = path.lower().endswith(".bvh")
    return {**({"engine": args.engine} if args.engine and not bvh else {}),
            **({"y_up": True} if args.bvh_y_up and bvh else {}),
            **({"in_place": True} if args.in_place else {})}


def _writers(capture, armature, settings, args: argparse.Namespace) -> dict:
    """option -> a function that writes that output of `capture` to a path (a folder for
    --overlay and --plots)."""
    import bpy

    export, files = _module("lampcap_addon.export"), _module("core.files.outputs")
    overlay, plots = _module("core.files.overlay"), _module("core.files.plots")
    return {
        "--export": lambda path: export.export_armature(
            bpy.context, armature, path, **_export_options(path, args)),
        "--tracks": lambda path: files.write_tracks_csv(capture, path),
        "--joints": lambda path: files.write_joints_csv(capture, path),
        "--report": lambda path: files.write_report_json(capture, path),
        "--overlay": lambda folder: overlay.write_overlays(capture.tracks, folder),
        "--plots": lambda folder: plots.write_plots(capture, folder, settings),
    }


def run(args: argparse.Namespace, outputs, interrupts) -> tuple[str, list[str]]:
    """Check every output can be written, capture, build the scene and write every requested
    file into `outputs` (a core.files.staging.Staging; the caller commits them); return a
    summary line and the warnings. Raises LampcapError with a message saying what to fix.
    `interrupts` is the run's console.Interrupts.

    Ctrl+C waits for the outputs' checks (a folder made is a folder recorded), the imports and
    Blender's start-up to end: Blender registers its add-ons one by one, going on past one that
    fails, so a KeyboardInterrupt there is swallowed and leaves Blender half set up (bpy 5.0
    crashed next); an import cut short makes the next import of the module fail oddly (numpy
    without numpy.matrix, OpenCV asking to install it)."""
    quiet = _module("lampcap_addon.console").quiet
    with interrupts.deferred():
        clash = _clash(args)
        if clash:
            raise _error(clash)
        planned = _plan(args, outputs)
        saving = _staged("--out", args.out, functools.partial(outputs.beside,
                                                              suffix=_SAVING_SUFFIX))
        with quiet():
            import bpy

            pipeline, inputs, capture_scene, _ = (_module(name) for name in (
                "core.pipeline", "lampcap_addon.inputs", "lampcap_addon.capture_scene",
                "lampcap_addon.export"))  # the exporters' module too, for the writers
    settings = inputs.make_settings(args.height, args.palette, mode=args.mode, fov_deg=args.fov,
                                    smoothing_hz=args.smoothing or None, base_frame=args.base_frame,
                                    ground_contact=args.ground_contact,
                                    contact_speed=args.contact_speed)
    capture = pipeline.capture(args.front, args.left, args.right, settings, progress=None)
    if not bpy.data.filepath:  # no .blend opened: start from an empty scene, not the cube
        with interrupts.deferred():
            bpy.ops.wm.read_factory_settings(use_empty=True)
    applied = capture_scene.apply_capture(bpy.context, capture)
    markers = _module("lampcap_addon.markers")  # the weak frames, as the add-on marks them
    markers.store_quality(applied.action, capture, applied.frame_start)
    markers.mark(bpy.context.scene, applied.action)
    writers = _writers(capture, applied.armature, settings, args)
    for option, path, staged in planned:
        with _writing(option, path), quiet():
            writers[option](staged)
    with _writing("--out", args.out), quiet():
        result = bpy.ops.wm.save_as_mainfile(filepath=saving, check_existing=False)
    if 'FINISHED' not in result or not os.path.exists(saving):
        raise _error(f"--out {args.out}: Blender could not save the file")
    summary = (f"lampcap: {capture.name}: {capture.frame_count} frames at {capture.fps:g} fps "
               f"keyed into {applied.action.name} on {applied.armature.name} "
               f"(frames {applied.frame_start}-{applied.frame_end}) -> {os.path.abspath(args.out)}")
    return summary, [*capture.warnings, *_unused_takes(args)]


def _failed(error: BaseException, outputs, held, interrupts) -> int:
    """Remove what the run wrote, say in one line why it failed; return the exit status.
    An error that is not a LampcapError (a bug, not a bad input) is raised again, with all
    that was held on stderr."""
    errors = _module("core.errors")
    message = outputs.unstaged(str(error))
    outputs.discard()
    if interrupts.signal == signal.SIGTERM:
        print("lampcap: terminated (SIGTERM); nothing was written", file=sys.stderr)
        return TERMINATED
    if interrupts or isinstance(error, KeyboardInterrupt):
        print("lampcap: cancelled; nothing was written", file=sys.stderr)
        return CANCELLED
    if not isinstance(error, errors.LampcapError):
        sys.stderr.write(held.text)
        raise error
    print(f"lampcap: error: {errors.one_line(message)}", file=sys.stderr)
    return 1


def _committed(outputs) -> list[str]:
    """outputs.commit(), its OSError as a LampcapError naming the file."""
    try:
        return outputs.commit()
    except OSError as e:
        raise _error(f"{e.filename}: cannot write it ({_describe(e)})") from e


def main(argv: list[str] | None = None) -> int:
    """Run the batch capture on a full command line `argv` (default: sys.argv: the program,
    then its arguments, or Blender's own before ``--``); return the exit status."""
    try:
        args = parse_args(script_args(sys.argv if argv is None else argv))
    except ArgumentError as e:
        print(f"lampcap: error: {e} (see --help)", file=sys.stderr)
        return 2
    console = _module("lampcap_addon.console")
    outputs, held = _module("core.files.staging").Staging(), console.HeldOutput(2)
    with console.Interrupts() as interrupts:
        try:
            with held:
                summary, warnings = run(args, outputs, interrupts)
                if interrupts:  # one was caught, and the run went on
                    raise KeyboardInterrupt
                with interrupts.shielded():
                    written = _committed(outputs)
        except BaseException as e:
            with interrupts.shielded():
                return _failed(e, outputs, held, interrupts)
        with interrupts.shielded():  # all is written: a late Ctrl+C does not cut this short
            sys.stderr.write(held.text)
            for warning in warnings:
                print(f"lampcap: warning: {warning}", file=sys.stderr)
            out = os.path.abspath(args.out)
            print(summary + "".join(f"\nlampcap: wrote {p}" for p in written if p != out))
    return 0


def command(argv: list[str]) -> int:
    """``blender --command lampcap ARGS`` (registered with bpy.utils.register_cli_command): the
    batch capture on ARGS, with the same options and exit statuses; returns the status, which
    Blender exits with."""
    return main(["lampcap", *argv])


def exit_process(status: int) -> None:
    """End the process with `status`.

    The bpy *module* of Blender 4.2 and 4.5 can fail in its own C++ teardown after Python has
    finished: 4.2 crashes (SIGSEGV: a space type frees a Python class after the interpreter is
    gone, once the glTF exporter has run), 4.5 may hang (its delayed-close thread deadlocks in a
    static destructor). Everything lampcap writes is written and flushed by then, so there the
    process ends without that teardown (os._exit). The Blender program and bpy 5.0 exit normally.
    Ctrl+C and SIGTERM are ignored from here on: the run is over, and its status is the one to
    report.
    """
    if threading.current_thread() is threading.main_thread():
        for sig in (signal.SIGINT, signal.SIGTERM):
            signal.signal(sig, signal.SIG_IGN)
    bpy = sys.modules.get("bpy")
    if bpy is not None and not bpy.app.binary_path and bpy.app.version < (5, 0, 0):
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(status)
    sys.exit(status)


if __name__ == "__main__":
    # `python lampcap_addon/batch.py` puts this folder first on sys.path, where its modules
    # (keys, console, export...) could shadow top-level ones: the package is loaded by path instead.
    here = os.path.dirname(os.path.abspath(__file__))
    if sys.path and os.path.abspath(sys.path[0] or ".") == here:
        sys.path.pop(0)
    exit_process(main())
