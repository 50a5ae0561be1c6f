"""The paper's Table 1 for ranked designs, and a contact table: header and rows, Markdown, CSV.

Table 1 (:func:`table_rows`): # | L1..Ln (cm) | S02 | R02 | ŵ12 | DOF | COAR02 | P, where
``#`` numbers the rows from 1 in the listed order. Lengths in cm, R02 in rad, S02 in control
steps.

Contact table (:func:`contact_rows`, the minor hits by default): seq | L1..Ln (cm) | outcome |
DOF | minor hits | contact steps | max pen. (cm) | parent, where ``seq`` is the design's
position in the search's test order and ``parent`` the seq it was permuted from. "minor hits"
and "contact steps" count steps (:class:`~armbox_gym.core.types.Evaluation`'s
``minor_hits`` and ``contact_steps``), "max pen." is ``max_penetration`` in cm (empty when
not recorded, for a row stored before schema 2). A successful design has no contact, so
Table 1 has none of these columns.
"""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Sequence
from pathlib import Path
from typing import NamedTuple

from agents.store import DesignRecord
from armbox_gym.core.files import atomic_write_text
from armbox_gym.core.metrics import format_measure

__all__ = [
    "CONTACT_MEASURES",
    "TABLE_MEASURES",
    "RankedDesign",
    "contact_rows",
    "csv_text",
    "markdown_text",
    "table_rows",
]

TABLE_MEASURES = ("S02", "R02", "ŵ12", "DOF", "COAR02", "P")
"""The measure columns of Table 1, after the link lengths."""

CONTACT_MEASURES = ("outcome", "DOF", "minor hits", "contact steps", "max pen. (cm)", "parent")
"""The columns of the contact table, after the link lengths."""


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
                format_measure(float(ev.joint_displacement)),
                format_measure(float(ev.manipulability)),
                str(ev.dof),
                format_measure(float(ev.coar)),
                format_measure(score),
            ]
        )
    return header, rows


def contact_rows(
    records: Sequence[DesignRecord], n_links: int
) -> tuple[list[str], list[list[str]]]:
    """The contact table as header and rows of strings, one row per record in the given order.

    Args:
        records: the designs to list (e.g. a search's minor hits), in order.
        n_links: the number of length columns (shorter designs get empty cells).

    Returns:
        (header, rows).
    """
    n = max((len(r.design) for r in records), default=n_links)
    header = ["seq", *(f"L{i + 1} (cm)" for i in range(n)), *CONTACT_MEASURES]
    rows = []
    for rec in records:
        ev = rec.evaluation
        lengths = [f"{x:g}" for x in rec.design] + [""] * (n - len(rec.design))
        pen = "" if math.isnan(ev.max_penetration) else f"{ev.max_penetration:.2f}"
        rows.append(
            [
                str(rec.seq),
                *lengths,
                ev.outcome.value,
                str(ev.dof),
                str(ev.minor_hits),
                str(ev.contact_steps),
                pen,
                "" if rec.parent is None else str(rec.parent),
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
        atomic_write_text(path, text)
    return text
