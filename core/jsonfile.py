"""Read the small JSON files users hand lampcap (palettes, bone maps)."""
from __future__ import annotations

import json
import os


def read_json(path: str, what: str, error: type[Exception]):
    """The parsed contents of a JSON file; raises `error` naming the file if it is missing or is
    not readable JSON. `what` names the kind of file in messages ("palette", "bone map")."""
    if not os.path.isfile(path):
        raise error(f"{path}: {what} file not found")
    try:
        with open(path, encoding="utf-8") as handle:
            return json.load(handle)
    except (OSError, ValueError) as problem:
        raise error(f"{path}: not a readable JSON {what} ({problem})") from problem
