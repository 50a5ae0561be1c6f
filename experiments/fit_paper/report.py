"""The fit's report: the count tables, the coupling notes, the pictures."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from armbox_gym.scene.model import Scene
from experiments.common import Output
from experiments.fit_paper.objective import (
    PAPER_EXAMPLE1,
    PAPER_UNIBODY,
    TARGET,
    factor,
    max_tested,
    relative_error,
)


def coupling_note(name: str, study: Any) -> str:
    """Markdown: what the trials measured about the counts the fit could not move apart."""
    done = [t.user_attrs["counts"] for t in study.trials if "tested" in t.user_attrs["counts"]]
    if name == "example1":
        conv = [c for c in done if c["stop_reason"] == "converged" and c["tested"] >= 1000]
        ratios = [c["tested"] / (c["new_successes"] + 1 + c["minor_hits"]) for c in conv]
        top = max(ratios, default=float("nan"))
        kind = sum(1 for c in done if c.get("winner", {}).get("ok"))
        paper_expanded = 1 + PAPER_EXAMPLE1["new_successes"] + PAPER_EXAMPLE1["minor_hits"]
        bound = max_tested(paper_expanded)
        return (
            "### What the fit could not move apart\n\n"
            "Every success and minor hit is expanded into its 20 two-link moves, and the "
            "search stops at the first generation without a success, so the designs tested "
            "are tied to the designs expanded. Of a design's 20 moves, one gives back its "
            "parent and 6 give designs its parent's moves gave already (+10 cm on link i and "
            "-10 cm on link j through a third link), so a design expanded after the first adds "
            "at most 13 new designs (`tests/agents/search/test_search.py` checks the bound, and "
            "that it is "
            f"reached). The paper expanded {paper_expanded} designs (31 successes, 174 minor "
            "hits and the initial design), so the search as the paper describes it can test at "
            f"most 1 + 20 + 13 x {paper_expanded - 1} = {bound:,} designs, not 3,326: no scene "
            f"matches all five counts. Over the {len(conv)} trials that converged after at "
            f"least 1,000 designs, at most {top:.1f} designs were tested per expanded design "
            "(13 would be a chain of designs, each in open space): our successes and minor hits "
            "lie in compact clusters whose moves overlap. So designs tested within 1.5x of "
            "3,326 needs far more expanded designs than the paper's 206, and the fit trades too "
            "few designs tested against too many successes. "
            f"{kind} of {len(done)} trials chose a design of the paper's kind (4 DOF, every "
            "kept link within 40 cm of the initial design); in the others the chosen 4-DOF "
            "or 5-DOF design has a link moved further, or no 4-DOF design succeeds."
        )
    reduced = sum(1 for c in done if c["reduced_dof_reduced"] > 0)
    whole = [c for c in done if c.get("initial_ok") and c["stop_reason"] != "budget"]
    per_success = min(
        (c["tested"] / c["new_successes"] for c in whole if c["new_successes"] > 100),
        default=float("nan"),
    )
    paper = PAPER_UNIBODY["tested"] / PAPER_UNIBODY["new_successes"]
    inside, outside = ball_sizes(5, 5)
    return (
        "### What the fit could not move apart\n\n"
        f"The reduced search on link 4 found a four-DOF design in {reduced} of {len(done)} "
        "trials: it moves 10 cm out of link 4 per generation and stops at the first "
        "generation without a success, and with link 4 at 10-20 cm joints 4 and 5 (both "
        "obstacle-avoidance points, both repelled) sit close together and crash; with none of "
        "those succeeding the search never reaches link 4 = 0 cm, although the full search "
        "finds such designs. The paper's search tested "
        f"{paper:.2f} designs per new success; over the {len(whole)} trials whose whole "
        "search succeeded from the initial design (more than 100 new successes), the fewest "
        f"was {per_success:.2f}. A search tests every move of every success, so that ratio is "
        "1 plus the untested neighbours of the success region per success: even a ball of "
        f"{inside:,} designs (all within 5 two-link moves of one design) has {outside:,} "
        f"neighbours outside it, {(inside + outside) / inside:.2f} designs tested per "
        "success. The paper's ratio needs a success region more compact than a ball of its "
        "size, cut off by the zero-length bound (links 4 and 5 are 4-5 moves from 0 cm), or "
        "a search that counted its designs otherwise."
    )


def ball_sizes(links: int, radius: int) -> tuple[int, int]:
    """The designs within ``radius`` two-link moves of one design, and those one move further.

    In the lattice of ``links`` link lengths with their sum fixed, a move adds a step to one
    link and takes it from another, so the distance between two designs is the sum of the
    positive differences (in steps). Counted in open space (no zero-length bound).

    >>> ball_sizes(5, 1)  # a design and its 20 moves; 110 designs two moves away
    (21, 110)
    """
    import itertools

    def within(r: int) -> int:
        return sum(
            1
            for x in itertools.product(range(-r, r + 1), repeat=links - 1)
            if sum(v for v in (*x, -sum(x)) if v > 0) <= r
        )

    inside = within(radius)
    return inside, within(radius + 1) - inside


def format_count(v: Any, capped: bool = False) -> str:
    text = f"{v:,}" if isinstance(v, int) else str(v)
    return f">= {text} (guard)" if capped else text


def report_rows(
    counts: Mapping[str, Any], paper: Mapping[str, int], original: Mapping[str, Any]
) -> list[list[Any]]:
    """Rows: count, fitted, paper, relative error, within 1.5x, original scene."""
    rows = []
    for k, v in paper.items():
        ratio = factor(counts[k], v)
        rows.append(
            [
                k,
                format_count(counts[k], k == "tested" and counts["stop_reason"] == "budget"),
                format_count(v),
                f"{relative_error(counts[k], v):+.0%}",
                "yes" if ratio <= TARGET else "no",
                format_count(
                    original.get(k, "-"), k == "tested" and original["stop_reason"] == "budget"
                ),
            ]
        )
    return rows


def draw_fitted(scene: Scene, out: Output, name: str) -> str | None:
    try:
        from armbox_gym.render import draw_evaluation
        from armbox_gym.sim.evaluation import evaluate_design
    except ImportError:
        return None
    from experiments.common import compact_png

    ev = evaluate_design(scene, scene.initial_design, record=True)
    path = out.path(f"{name}_fitted.png")
    draw_evaluation(scene, ev, path)
    compact_png(path)
    return path.name
