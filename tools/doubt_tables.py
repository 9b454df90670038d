"""How well lampcap's doubtful stretches cover its wrong lamp-frames, for both benchmarks'
outputs (tools/bench_real_takes.py, tools/bench_tracking.py): scores and their tables."""
from __future__ import annotations

import numpy as np

from package import load_lampcap

load_lampcap()
from lampcap.core import metrics  # noqa: E402
from lampcap.core.lamps import VIEWS  # noqa: E402
from lampcap.core.tracking.doubt import covered, used_lamps  # noqa: E402

NONE = metrics.DoubtScores(0, 0, 0, 0)


def doubt_of(xy: np.ndarray, state: np.ndarray, true_xy: np.ndarray, visible: np.ndarray,
             radius: float, stretches: list[dict], view: str) -> metrics.DoubtScores:
    """core.metrics.doubt_scores of one view's doubtful stretches (as report.json lists them)
    against its truth, over the lamps a capture takes from the view; the tracks and the truth
    are cut to the shorter."""
    n = min(len(xy), len(true_xy))
    return metrics.doubt_scores(xy[:n], state[:n], true_xy[:n], visible[:n], radius,
                                covered(stretches, n), used_lamps(view))


def _row(label: str, stretches, s: metrics.DoubtScores) -> str:
    return (f"| {label} | {stretches} | {s.flagged} of {s.reported} "
            f"({100 * s.flagged / max(s.reported, 1):.1f}%) | {s.wrong} | "
            f"{100 * s.precision:.1f}% | {100 * s.recall:.1f}% |")


_HEAD = ["| {} | stretches | doubtful lamp-frames | wrong lamp-frames | precision | recall |",
         "|---|---|---:|---:|---:|---:|"]


def capture_doubt_table(rows: list[tuple[str, dict[str, int], dict[str, metrics.DoubtScores]]]
                        ) -> str:
    """Per capture (name, stretches per view, scores per view) and pooled per view and in all:
    the stretches (F / L / R), the share of reported visible lamp-frames they flag, and their
    precision and recall against the lamp-frames off their lamp."""
    lines = [_HEAD[0].format("capture"), _HEAD[1]]
    for name, stretches, doubt in rows:
        lines.append(_row(name, " / ".join(str(stretches[v]) for v in VIEWS),
                          sum(doubt.values(), NONE)))
    if rows:
        for view in VIEWS:
            lines.append(_row(f"pooled, {view}", sum(r[1][view] for r in rows),
                              sum((r[2][view] for r in rows), NONE)))
        lines.append(_row("pooled", sum(sum(r[1].values()) for r in rows),
                          sum((s for r in rows for s in r[2].values()), NONE)))
    return "\n".join(lines)


def take_doubt_table(doubt: dict[str, tuple[int, metrics.DoubtScores]]) -> str:
    """Per take (its stretches and scores, all views summed) and pooled: as
    capture_doubt_table."""
    lines = [_HEAD[0].format("take"), _HEAD[1]]
    for name, (stretches, s) in doubt.items():
        lines.append(_row(name, stretches, s))
    if doubt:
        lines.append(_row("pooled", sum(n for n, _ in doubt.values()),
                          sum((s for _, s in doubt.values()), NONE)))
    return "\n".join(lines)
