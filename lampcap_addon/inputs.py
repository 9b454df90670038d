"""Turn what the user picked (height, palette file) into core Settings, for operator and batch."""
from __future__ import annotations

import json
import os

from ..core.errors import LampcapError, PaletteError
from ..core.lamps import LAMPS
from ..core.settings import Settings


def read_palette(path: str) -> dict[str, float]:
    """Read a palette file: a JSON object mapping lamp names to hues in degrees.

    Lamps the file does not name keep their default hue. Uses core's own reader when core has
    one (``core.palette.load_palette``).
    """
    try:
        from ..core.palette import load_palette  # the lead's reader, if present
    except ImportError:
        load_palette = None
    if load_palette is not None:
        return dict(load_palette(path))
    if not os.path.isfile(path):
        raise PaletteError(f"{path}: palette file not found")
    try:
        with open(path, encoding="utf-8") as f:
            data = json.load(f)
    except (OSError, ValueError) as e:
        raise PaletteError(f"{path}: not a readable JSON palette ({e})") from e
    if not isinstance(data, dict):
        raise PaletteError(f"{path}: expected a JSON object of lamp name -> hue in degrees")
    unknown = sorted(set(data) - set(LAMPS))
    if unknown:
        raise PaletteError(f"{path}: unknown lamps {', '.join(unknown)}; "
                           f"lamp names are {', '.join(LAMPS)}")
    palette = dict(Settings().palette)
    for name, hue in data.items():
        if not isinstance(hue, (int, float)) or isinstance(hue, bool):
            raise PaletteError(f"{path}: the hue of {name} must be a number of degrees")
        palette[name] = float(hue) % 360.0
    return palette


def make_settings(subject_height: float = 1.70, palette_path: str = "") -> Settings:
    """Settings for a capture from the subject's height in metres and an optional palette."""
    if not 0.3 <= subject_height <= 3.0:
        raise LampcapError(f"subject height {subject_height} m: give the performer's height "
                           "in metres (0.3 to 3.0)")
    kwargs = {"subject_height": float(subject_height)}
    if palette_path:
        kwargs["palette"] = read_palette(palette_path)
    return Settings(**kwargs)
