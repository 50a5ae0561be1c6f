"""The paper's Table 1 for ranked designs: header and rows, Markdown and CSV.

Columns: # | L1..Ln (cm) | S02 | R02 | ŵ12 | DOF | COAR02 | P, where ``#`` numbers the rows
from 1 in the listed order. Lengths in cm, R02 in rad, S02 in control steps.
"""

from __future__ import annotations

import csv
import io
from collections.abc import Sequence
from pathlib import Path
from typing import NamedTuple

from agents.store import DesignRecord

__all__ = ["TABLE_MEASURES", "RankedDesign", "csv_text", "markdown_text", "table_rows"]

TABLE_MEASURES = ("S02", "R02", "ŵ12", "DOF", "COAR02", "P")
"""The measure columns of Table 1, after the link lengths."""


class RankedDesign(NamedTuple):
    """A successful design with its performance score P (eq. 25; lower is better)."""

    record: DesignRecord
    score: float


def table_rows(ranked: Sequence[RankedDesign], n_links: int) -> tuple[list[str], list[list[str]]]:
    """Table 1 as header and rows of strings, one row per design in the given order.

    Args:
        ranked: the designs to list, in order.
        n_links: the number of length columns (shorter designs get empty cells).

    Returns:
        (header, rows).
    """
    n = max((len(x.record.design) for x in ranked), default=n_links)
    header = ["#", *(f"L{i + 1} (cm)" for i in range(n)), *TABLE_MEASURES]
    rows = []
    for k, (rec, score) in enumerate(ranked, start=1):
        ev = rec.evaluation
        lengths = [f"{x:g}" for x in rec.design] + [""] * (n - len(rec.design))
        rows.append(
            [
                str(k),
                *lengths,
                str(ev.steps),
                f"{ev.joint_displacement:.2f}",
                f"{ev.manipulability:.2f}",
                str(ev.dof),
                f"{ev.coar:.2f}",
                f"{score:.2f}",
            ]
        )
    return header, rows


def markdown_text(header: Sequence[str], rows: Sequence[Sequence[str]]) -> str:
    """A right-aligned Markdown table, one line per row, ending in a newline."""
    lines = ["| " + " | ".join(header) + " |", "|" + "---:|" * len(header)]
    lines += ["| " + " | ".join(row) + " |" for row in rows]
    return "\n".join(lines) + "\n"


def csv_text(
    header: Sequence[str], rows: Sequence[Sequence[str]], path: str | Path | None = None
) -> str:
    """The table as CSV text (UTF-8), written to ``path`` if given."""
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(header)
    writer.writerows(rows)
    text = buffer.getvalue()
    if path is not None:
        Path(path).write_text(text, encoding="utf-8")
    return text
