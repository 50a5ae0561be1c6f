"""What a search returns: its records, their ranking by eq. (25) (section 5), Table 1 exports.

Besides Table 1 (the successes), :meth:`SearchResult.contact_table` lists the designs whose
links touched the enclosure (the minor hits by default) with how long and how deep
(``minor_hits``, ``contact_steps``, ``max_penetration``).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path

from agents.permutations import add_link, obeys_min_link_length, skipped_permutations
from agents.search.settings import SearchSettings
from agents.search.tables import (
    RankedDesign,
    contact_rows,
    csv_text,
    markdown_text,
    table_rows,
)
from agents.store import DesignRecord
from armbox_gym.core.metrics import evaluation_scores
from armbox_gym.core.types import Design, Outcome

__all__ = ["RankedDesign", "SearchResult"]


@dataclass(frozen=True)
class SearchResult:
    """The records of a search run, with ranking and Table 1 style export.

    Attributes:
        run_id: the run's id in its store.
        scene: the scene name.
        settings: the search settings.
        initial_design: the initial design, cm.
        records: every tested design in test order (``records[k].seq == k``).
        finished: whether the search ran to its end (not interrupted).
        stop_reason: ``"converged"`` (a generation without a new success), ``"exhausted"``
            (nothing left to permute), ``"budget"``, ``"already finished"`` (a resumed run
            that had finished: nothing changed), or None if not known (a loaded run).
        store_path: the results database, or None for an in-memory store.
    """

    run_id: int
    scene: str
    settings: SearchSettings
    initial_design: Design
    records: tuple[DesignRecord, ...]
    finished: bool = True
    stop_reason: str | None = None
    store_path: str | None = None

    def successes(self) -> list[DesignRecord]:
        """The successful designs, in test order."""
        return [r for r in self.records if r.evaluation.outcome is Outcome.SUCCESS]

    def minor_hits(self) -> list[DesignRecord]:
        """The minor-hit designs, in test order."""
        return [r for r in self.records if r.evaluation.outcome is Outcome.MINOR_HIT]

    def skipped(self) -> list[Design]:
        """The designs the search's moves reached but skipped for ``min_link_length``.

        Real link lengths (beyond the paper): a move that leaves a link neither removed nor
        at least ``min_link_length`` cm long is never evaluated. These are those designs,
        each once, in the order the search first reached them (from the records' expanded
        designs, so a reloaded run gives the same list); [] without the rule. The last
        generation's moves count only if it had a success (else the search stopped there,
        converged, and would not have tested them anyway).
        """
        s = self.settings
        rule = s.link_rule
        if rule <= 0.0 or not self.records:
            return []
        last = self.records[-1].generation
        if last > 0 and not any(
            r.generation == last and r.evaluation.outcome is Outcome.SUCCESS for r in self.records
        ):
            last -= 1  # converged: the last generation was not expanded for testing
        out: dict[Design, None] = {}
        for r in self.records:
            if r.generation > last:
                break
            outcome = r.evaluation.outcome
            if outcome is Outcome.SUCCESS or (s.expand_minor_hits and outcome is Outcome.MINOR_HIT):
                for d in skipped_permutations(
                    r.design,
                    s.step,
                    min_length=s.min_length,
                    reduce_link=s.reduce_link,
                    min_link_length=rule,
                ):
                    out.setdefault(d)
            elif r.seq == 0 and s.add_link_if_initial_fails and (s.budget or 2) > 1:
                added = add_link(self.initial_design)
                if not obeys_min_link_length(added, rule):
                    out.setdefault(added)
        return list(out)

    def ranked(
        self, weights: Mapping[str, float] | None = None, top: int | None = None
    ) -> list[RankedDesign]:
        """The successful designs by ascending P of eq. (25), ties broken by test order.

        A success with an undefined measure (NaN COAR, say) has P NaN
        (:func:`~armbox_gym.core.metrics.evaluation_scores`): it is ranked after every other,
        in test order, and its table row shows ``-`` for P.

        Args:
            weights: the k's of eq. (25) by measure name ("dof", "coar", "joint_displacement",
                "manipulability", "steps"); missing ones are 1 (the paper's choice).
            top: keep only the best ``top`` designs; None keeps all.

        Returns:
            The ranked designs with their scores.
        """
        ok = self.successes()
        if not ok:
            return []
        scores = evaluation_scores([r.evaluation for r in ok], weights)
        ranked = sorted(
            (RankedDesign(r, float(p)) for r, p in zip(ok, scores, strict=True)),
            key=lambda x: (
                math.isnan(x.score),
                0.0 if math.isnan(x.score) else x.score,
                x.record.seq,
            ),
        )
        return ranked if top is None else ranked[:top]

    def table(
        self,
        weights: Mapping[str, float] | None = None,
        top: int | None = None,
        order: str = "rank",
    ) -> tuple[list[str], list[list[str]]]:
        """The paper's Table 1 as header and rows of strings (see :mod:`agents.search.tables`).

        Args:
            weights: the k's of eq. (25), see :meth:`ranked`.
            top: list only the best ``top`` designs (by P) ; None lists all successes.
            order: ``"rank"`` (ascending P) or ``"seq"`` (test order, as in the paper).

        Returns:
            (header, rows).
        """
        if order not in ("rank", "seq"):
            raise ValueError(f"order must be 'rank' or 'seq', got {order!r}")
        ranked = self.ranked(weights, top)
        if order == "seq":
            ranked.sort(key=lambda x: x.record.seq)
        return table_rows(ranked, len(self.initial_design))

    def to_markdown(
        self,
        weights: Mapping[str, float] | None = None,
        top: int | None = None,
        order: str = "rank",
    ) -> str:
        """The successful designs as a Markdown table in the format of the paper's Table 1.

        Args:
            weights: the k's of eq. (25), see :meth:`ranked`.
            top: list only the best ``top`` designs; None lists all successes.
            order: ``"rank"`` (ascending P) or ``"seq"`` (test order).

        Returns:
            The table, one line per design, ending in a newline.
        """
        return markdown_text(*self.table(weights, top, order))

    def to_csv(
        self,
        path: str | Path | None = None,
        weights: Mapping[str, float] | None = None,
        top: int | None = None,
        order: str = "rank",
    ) -> str:
        """The Table 1 rows as CSV (UTF-8), written to ``path`` if given.

        Args:
            path: a file to write, or None.
            weights: the k's of eq. (25), see :meth:`ranked`.
            top: list only the best ``top`` designs; None lists all successes.
            order: ``"rank"`` (ascending P) or ``"seq"`` (test order).

        Returns:
            The CSV text.
        """
        header, rows = self.table(weights, top, order)
        return csv_text(header, rows, path)

    def contact_table(
        self, outcomes: Iterable[Outcome | str] = (Outcome.MINOR_HIT,)
    ) -> tuple[list[str], list[list[str]]]:
        """The designs of the given outcomes in test order, with their contact measures.

        Args:
            outcomes: which designs to list (default the minor hits); e.g. add
                ``Outcome.CRASH`` to see the crashes' contacts too.

        Returns:
            (header, rows) of :func:`agents.search.tables.contact_rows`.
        """
        keep = {Outcome(o) for o in outcomes}
        chosen = [r for r in self.records if r.evaluation.outcome in keep]
        return contact_rows(chosen, len(self.initial_design))

    def contacts_to_markdown(self, outcomes: Iterable[Outcome | str] = (Outcome.MINOR_HIT,)) -> str:
        """:meth:`contact_table` as a Markdown table, ending in a newline."""
        return markdown_text(*self.contact_table(outcomes))

    def contacts_to_csv(
        self,
        path: str | Path | None = None,
        outcomes: Iterable[Outcome | str] = (Outcome.MINOR_HIT,),
    ) -> str:
        """:meth:`contact_table` as CSV (UTF-8), written to ``path`` if given."""
        return csv_text(*self.contact_table(outcomes), path)
