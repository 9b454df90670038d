"""A take's tracked frames, one row a frame, stacked into one array a field."""
from __future__ import annotations

from typing import Iterable

import numpy as np

from .tracker import TrackedFrame


def stacked(frames: Iterable[TrackedFrame], chunk: int = 1024) -> TrackedFrame:
    """The frames' fields stacked into arrays, (F, ...) each (frames yields at least one).

    Gathered chunk frames at a time: a long take holds its arrays' bytes, not a small array
    object per frame and field (a 10-minute take at 20 frames/s would hold 60,000 of them).
    """
    chunks, rows = [], []
    for frame in frames:
        rows.append(frame)
        if len(rows) == chunk:
            chunks.append([np.stack(field) for field in zip(*rows)])
            rows = []
    if rows:
        chunks.append([np.stack(field) for field in zip(*rows)])
    # Copied into place chunk by chunk, each dropped once copied: the take's arrays are held
    # about once, not twice.
    chunks.reverse()
    total = sum(len(chunk[0]) for chunk in chunks)
    fields = [np.empty((total,) + part.shape[1:], part.dtype) for part in chunks[-1]]
    start = 0
    while chunks:
        chunk = chunks.pop()
        for field, part in zip(fields, chunk):
            field[start:start + len(part)] = part
        start += len(chunk[0])
    return TrackedFrame(*fields)
