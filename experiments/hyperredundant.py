"""The paper's hyper-redundant example (section 7, Fig. 18) and the search's DOF reduction from it.

Paper, section 7: "A 10-DOF hyperredundant robotic arm design is shown in Figure 18a, and in
Figure 18b, it is shown reaching all of the target workspace. This demonstrates that as many as
eight obstacle-avoidance points can be controlled simultaneously." Section 4: "An excess of
links can be determined by setting the minimum link length to zero; therefore, a search may
result in the elimination of links, minimizing the required DOF", and "One variation of the
search strategy is to permute links such that only one link at a time is targeted for
reduction; this often quickly results in minimal DOF designs."

What this script does, in the shipped ``hyperredundant`` scene (a 70 cm corridor with two
45-degree bends; initial design 10 x 40 cm):

1. Evaluates the initial design (Fig. 18b) with the null-space controller (eq. 20), reports its
   measures S02, R02 (eq. 27), COAR02 (eq. 26), the normalised manipulability w12 (eq. 30) and
   DOF, counts how many of its N = n - 2 = 8 obstacle-avoidance points were inside a repelling
   field at once (eqs. 23-24), and draws its stroboscope and COAR over time (Fig. 10b style).
   The lower-DOF designs of the same total length named in the scene file are evaluated beside
   it.
2. Runs the heuristic search (section 4: two-link moves of ``step`` cm, minimum length 0, so a
   link can be removed) from it with a budget: every design has n(n-1) = 90 moves, so the
   breadth-first generations grow as 1, 90, ~1,600, ~13,000, ~67,000 and a budget decides how
   deep it gets. P of eq. (25) ranks the successes.
3. Runs the paper's one-link-at-a-time variation (``SearchSettings(reduce_link=k)``) as a
   greedy chain: each round runs one reduced search per remaining link from the current design,
   pools the successes with fewer DOF, and continues from the one with the lowest P among them;
   it stops when a round removes no link. Draws the fewest-DOF design found.

Run ``python -m experiments.hyperredundant [--quick] [--out DIR] [--workers K]``; the outputs
(``results.md``, ``config.json``, ``*.png``, ``search.sqlite``) go to
``experiments/results/hyperredundant/``. Units: cm, rad, control steps.
"""

from __future__ import annotations

import dataclasses
from collections import Counter
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from agents.heuristic_search import DesignRecord, SearchResult, SearchSettings, heuristic_search
from agents.permutations import dof as design_dof
from agents.store import ResultStore
from armbox_gym.core.design_space import format_design
from armbox_gym.core.metrics import evaluation_scores, format_measure
from armbox_gym.core.types import Design, Evaluation, Outcome
from armbox_gym.scene.model import Scene
from armbox_gym.sim.evaluation import TestTrajectory, evaluate_design
from experiments.common import Output, compact_png, experiment_parser, markdown_table

NAME = "hyperredundant"

PNG_DPI = 100
"""Resolution of the PNGs written here (the library's default is 110)."""


@dataclass(frozen=True)
class HyperredundantConfig:
    """Settings of the hyper-redundant experiment (cm, control steps)."""

    scene: str = "hyperredundant"
    """The shipped scene (Fig. 18): corridor with two 45-degree bends, 10 x 40 cm design."""
    step: float = 10.0
    """Length moved between two links per permutation, cm (the paper's 10 cm)."""
    min_length: float = 0.0
    """Shortest link, cm; 0 lets the search remove links (section 4)."""
    budget: int = 40_000
    """Evaluations of the full heuristic search (about 4 min on 2 cores; gen 4 is partial)."""
    reduce_rounds: int = 10
    """Rounds of the one-link-at-a-time chain at most (each may remove one DOF)."""
    reduce_budget: int = 2_000
    """Evaluations of each reduced search (one link targeted) at most."""
    reduce_links: tuple[int, ...] | None = None
    """Links (0-based) the chain targets each round, or None for every link still present."""
    comparisons: tuple[tuple[float, ...], ...] = (
        (80.0, 0.0, 80.0, 0.0, 80.0, 0.0, 80.0, 0.0, 80.0, 0.0),
        (100.0, 100.0, 100.0, 100.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0),
    )
    """Same-length designs with fewer DOF evaluated beside the initial one (from the scene file)."""
    top: int = 10
    """Ranked successes listed in the report."""
    workers: int = 2
    """Evaluation processes (``agents.executors.ProcessPoolBackend``)."""


QUICK = HyperredundantConfig(budget=100, reduce_rounds=1, reduce_budget=40, reduce_links=(9,))
"""``--quick``: a run of seconds (the chain targets only the last link, which it can remove)."""


# --------------------------------------------------------------------------- the 10-DOF design


@dataclass(frozen=True)
class Replay:
    """A test trajectory re-run step by step to see which repelling fields act (eqs. 23-24).

    Attributes:
        evaluation: the evaluation, identical to ``evaluate_design(..., record=True)``.
        active: (T, N) whether each obstacle-avoidance point was inside a repelling field on
            each step.
    """

    evaluation: Evaluation
    active: np.ndarray

    @property
    def max_active(self) -> int:
        """Most obstacle-avoidance points inside fields on one step."""
        return int(self.active.sum(axis=1).max()) if self.active.size else 0

    @property
    def ever_active(self) -> int:
        """Obstacle-avoidance points that were inside a field on some step."""
        return int(self.active.any(axis=0).sum()) if self.active.size else 0


def replay(scene: Scene, lengths: Sequence[float]) -> Replay:
    """Run the paper's controller (eq. 20) on ``lengths`` and log the active fields per step.

    This is :func:`armbox_gym.sim.evaluation.evaluate_design`'s loop, with the mask of points inside
    a field (``TestTrajectory.repelling_velocities``) read before each step.

    Args:
        scene: the scene.
        lengths: (n,) link lengths, cm.

    Returns:
        The evaluation and the (T, N) activity mask.
    """
    task = TestTrajectory.from_scene(scene, lengths, record=True)
    masks: list[np.ndarray] = []
    while not task.done:
        masks.append(task.repelling_velocities()[1])
        report = task.step(task.baseline_velocity())
        if report.outcome is Outcome.SINGULAR:  # the step was refused: not applied
            masks.pop()
    n_obs = max(task.n - 2, 0)
    return Replay(task.result(), np.array(masks, dtype=bool).reshape(-1, n_obs))


def measures(ev: Evaluation) -> dict[str, Any]:
    """S02, R02, COAR02, w12 and DOF of an evaluation (NaN measures as None)."""

    def num(x: float) -> float | None:
        return None if not np.isfinite(x) else round(float(x), 4)

    return {
        "design": list(ev.lengths),
        "outcome": ev.outcome.value,
        "S02": ev.steps if ev.completed else None,
        "R02": num(ev.joint_displacement),
        "COAR02": num(ev.coar),
        "w12": num(ev.manipulability),
        "DOF": ev.dof,
        "t0": ev.t0,
        "t1": ev.t1,
        "t2": ev.t2,
        "message": ev.message,
    }


# --------------------------------------------------------------------------- the searches


def summarize(result: SearchResult) -> dict[str, Any]:
    """Counts of a search: tested, outcomes, successes by DOF, generations, fewest-DOF success."""
    records = result.records
    ok = result.successes()
    fewest = min(ok, key=lambda r: (r.evaluation.dof, r.seq), default=None)
    return {
        "tested": len(records),
        "stop_reason": result.stop_reason,
        "outcomes": dict(sorted(Counter(r.evaluation.outcome.value for r in records).items())),
        "successes": len(ok),
        "minor_hits": len(result.minor_hits()),
        "successes_by_dof": {
            str(k): v
            for k, v in sorted(Counter(r.evaluation.dof for r in ok).items(), reverse=True)
        },
        "tested_by_dof": {
            str(k): v
            for k, v in sorted(Counter(design_dof(r.design) for r in records).items(), reverse=True)
        },
        "tested_by_generation": {
            str(k): v for k, v in sorted(Counter(r.generation for r in records).items())
        },
        "fewest_dof": None if fewest is None else fewest.evaluation.dof,
        "fewest_dof_design": None if fewest is None else list(fewest.design),
    }


def pick_lowest_p(records: Sequence[DesignRecord]) -> DesignRecord:
    """The record with the lowest P (eq. 25, all k = 1) among ``records``; ties: first."""
    scores = evaluation_scores([r.evaluation for r in records])
    return records[int(np.argmin(scores))]


def reduce_dof(scene: Scene, cfg: HyperredundantConfig, backend: Any, store: Any) -> dict[str, Any]:
    """The one-link-at-a-time variation of section 4, chained greedily round by round.

    Each round runs ``SearchSettings(reduce_link=k)`` from the current design for every link
    ``k`` still present (or those in ``cfg.reduce_links``), pools the successes with fewer DOF
    than the current design, keeps those with the fewest DOF and continues from the one with the
    lowest P among them (eq. 25, all k = 1).

    Args:
        scene: the scene.
        cfg: the settings.
        backend: the evaluation backend (shared with the full search).
        store: the results store every reduced search is recorded in.

    Returns:
        ``rounds`` (per round: the start design, per targeted link its counts, the chosen
        design) and ``final`` (the design, its DOF and its evaluation's measures).
    """
    current: Design = tuple(float(x) for x in scene.initial_design)
    rounds: list[dict[str, Any]] = []
    tested = 0
    final_record: DesignRecord | None = None
    for _ in range(cfg.reduce_rounds):
        start_dof = design_dof(current)
        links = [
            k
            for k in (range(len(current)) if cfg.reduce_links is None else cfg.reduce_links)
            if current[k] > 0
        ]
        pool: list[DesignRecord] = []
        per_link = []
        for k in links:
            settings = SearchSettings(
                step=cfg.step, min_length=cfg.min_length, reduce_link=k, budget=cfg.reduce_budget
            )
            result = heuristic_search(
                scene,
                settings,
                backend=backend,
                store=store,
                progress=False,
                initial_design=current,
            )
            reduced = [r for r in result.successes() if r.evaluation.dof < start_dof]
            tested += len(result.records)
            per_link.append(
                {
                    "link": k,
                    "tested": len(result.records),
                    "successes": len(result.successes()),
                    "fewer_dof_successes": len(reduced),
                    "stop_reason": result.stop_reason,
                }
            )
            pool += reduced
        entry: dict[str, Any] = {"start": list(current), "dof": start_dof, "links": per_link}
        if not pool:
            entry["chosen"] = None
            rounds.append(entry)
            break
        fewest = min(r.evaluation.dof for r in pool)
        best = pick_lowest_p([r for r in pool if r.evaluation.dof == fewest])
        entry["chosen"] = list(best.design)
        entry["chosen_dof"] = best.evaluation.dof
        entry["candidates"] = sum(1 for r in pool if r.evaluation.dof == fewest)
        rounds.append(entry)
        current = best.design
        final_record = best
    return {
        "rounds": rounds,
        "tested": tested,
        "final": list(current),
        "final_dof": design_dof(current),
        "final_measures": None if final_record is None else measures(final_record.evaluation),
    }


# --------------------------------------------------------------------------- drawing


def _figure(size: tuple[float, float]) -> Any:
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=size, dpi=PNG_DPI, layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def draw_design(scene: Scene, ev: Evaluation, path: Path, title: str) -> Path:
    """The stroboscope of a design's test trajectory (Fig. 18b style), as a small PNG."""
    from armbox_gym.render import draw_trajectory

    fig = _figure((7.0, 4.3))
    ax = fig.add_subplot()
    draw_trajectory(scene, ev, ax=ax)
    ax.set_title(title, fontsize=9, loc="left")
    fig.savefig(path, dpi=PNG_DPI, facecolor="white")
    compact_png(path)
    return path


def draw_coar(ev: Evaluation, active: np.ndarray, path: Path) -> Path:
    """COAR per step (eq. 22) and the number of obstacle-avoidance points inside fields."""
    from armbox_gym.render import plot_coar

    fig = _figure((7.0, 4.6))
    ax1, ax2 = fig.subplots(2, 1, sharex=True, height_ratios=[1.6, 1.0])
    plot_coar(ev, ax=ax1)
    ax1.set_xlabel("")
    steps = np.arange(1, len(active) + 1)
    ax2.step(steps, active.sum(axis=1), where="post", color="#ef6c00", lw=1.2)
    ax2.set_ylim(0, active.shape[1] + 0.5)
    ax2.set_ylabel("points in fields", fontsize=8)
    ax2.set_xlabel("step")
    ax2.tick_params(labelsize=8)
    ax2.set_title(
        f"obstacle-avoidance points inside a repelling field (of N = {active.shape[1]})",
        fontsize=9,
        loc="left",
    )
    fig.savefig(path, dpi=PNG_DPI, facecolor="white")
    compact_png(path)
    return path


# --------------------------------------------------------------------------- the report


def _measure_row(label: str, m: dict[str, Any], p: float | None = None) -> list[Any]:
    return [
        label,
        format_design(m["design"]),
        m["outcome"],
        m["S02"],
        m["R02"],
        m["COAR02"],
        m["w12"],
        m["DOF"],
        p,
    ]


MEASURE_HEADER = [
    "design",
    "links (cm)",
    "outcome",
    "S02",
    "R02 (rad)",
    "COAR02",
    "ŵ12",
    "DOF",
    "P",
]


def report_sections(
    cfg: HyperredundantConfig,
    initial: dict[str, Any],
    comparisons: list[dict[str, Any]],
    search: dict[str, Any],
    ranked_table: str,
    chain: dict[str, Any],
) -> list[str]:
    """The sections of ``results.md``."""
    m = initial["measures"]
    rows = [_measure_row("initial (Fig. 18)", m, initial.get("P"))]
    rows += [_measure_row("fewer DOF, same length", c, None) for c in comparisons]
    if chain["final_measures"] is not None:
        rows.append(_measure_row("fewest DOF (reduced chain)", chain["final_measures"], None))
    paper = "## The paper and us\n\n" + markdown_table(
        ["", "paper", "ours"],
        [
            [
                "10-DOF design reaches all of the target workspace (Fig. 18b)",
                "yes (Fig. 18; no measures given)",
                f"{m['outcome']}: S02 = {format_measure(m['S02'])}, "
                f"COAR02 = {format_measure(m['COAR02'])}",
            ],
            [
                "obstacle-avoidance points controlled at once",
                "as many as eight (N = n - 2)",
                f"{initial['max_active']} of {initial['n_points']} inside fields on one "
                f"step; {initial['ever_active']} ever",
            ],
            [
                "search removes links (min length 0)",
                "may eliminate links, minimizing the DOF (section 4)",
                f"full search, budget {cfg.budget}: "
                f"fewest DOF {format_measure(search['fewest_dof'])}",
            ],
            [
                "one link targeted at a time",
                "often quickly results in minimal DOF designs",
                f"10 -> {chain['final_dof']} DOF in {chain['tested']} evaluations",
            ],
        ],
    )
    design = (
        "## The 10-DOF design (Fig. 18)\n\n"
        f"Scene `{cfg.scene}`, initial design {format_design(m['design'])} cm; "
        f"t0 = {m['t0']}, t1 = {m['t1']}, t2 = {m['t2']} steps. P is eq. (25) with all k = 1, "
        "relative to the full search's successes (it has no meaning for one design alone). "
        "The same total length (400 cm) with fewer DOF, as named in the scene file:\n\n"
        + markdown_table(MEASURE_HEADER, rows)
        + "\n![stroboscope of the 10-DOF design](fig18.png)\n\n"
        "![COAR and active repelling fields per step](coar.png)\n"
    )
    s = search
    gen_rows = [[g, n] for g, n in s["tested_by_generation"].items()]
    dof_rows = [
        [d, s["tested_by_dof"].get(d, 0), s["successes_by_dof"].get(d, 0)]
        for d in s["tested_by_dof"]
    ]
    full = (
        "## The heuristic search from it\n\n"
        f"Two-link moves of {cfg.step:g} cm, minimum length {cfg.min_length:g} cm, "
        f"budget {cfg.budget} evaluations, stop reason `{s['stop_reason']}`: "
        f"{s['tested']} designs tested, {s['successes']} successes, "
        f"{s['minor_hits']} minor hits; outcomes {s['outcomes']}. "
        "With 90 moves per design the breadth-first generations grow fast; a 40 cm link "
        "needs four moves to reach 0 cm, so no design with fewer DOF exists before "
        "generation 4.\n\n"
        + markdown_table(["generation", "tested"], gen_rows)
        + "\n"
        + markdown_table(["DOF", "tested", "successes"], dof_rows)
        + f"\nFewest-DOF success: {format_measure(s['fewest_dof'])} DOF, "
        f"{format_design(s['fewest_dof_design'] or [])} cm.\n\n"
        f"Best {cfg.top} successes by P (eq. 25, all k = 1), format of Table 1:\n\n" + ranked_table
    )
    chain_rows = []
    for k, r in enumerate(chain["rounds"], start=1):
        links = ", ".join(
            f"{x['link'] + 1}: {x['fewer_dof_successes']}/{x['tested']}" for x in r["links"]
        )
        chosen = "-" if r["chosen"] is None else format_design(r["chosen"])
        chain_rows.append([k, r["dof"], links, chosen])
    reduced = (
        "## One link targeted at a time (section 4's variation)\n\n"
        f"Each round runs `SearchSettings(reduce_link=k)` (budget {cfg.reduce_budget} each) "
        "for every link still present, from the current design; the successes with fewer DOF "
        "are pooled and the one with the lowest P continues. Per link: fewer-DOF successes / "
        "designs tested (links numbered from 1 at the base).\n\n"
        + markdown_table(["round", "DOF at start", "link: fewer-DOF/tested", "chosen"], chain_rows)
        + f"\nFinal: {format_design(chain['final'])} cm, {chain['final_dof']} DOF, after "
        f"{chain['tested']} evaluations.\n\n"
        "![the fewest-DOF design](fewest_dof.png)\n"
    )
    return [paper, design, full, reduced]


def run(
    cfg: HyperredundantConfig, out: Output, argv: Sequence[str] | None = None
) -> dict[str, Any]:
    """Run the experiment and write its outputs; returns the summary written to summary.json."""
    from agents.executors import ProcessPoolBackend
    from armbox_gym.scene.library import load_scene

    scene = load_scene(cfg.scene)
    search_settings = SearchSettings(step=cfg.step, min_length=cfg.min_length, budget=cfg.budget)
    out.save_config(
        cfg,
        seeds=[],
        argv=argv,
        scene_sha256=scene.source_hash,
        search_settings=search_settings.to_dict(),
        note="deterministic: no random numbers are drawn",
    )
    rep = replay(scene, scene.initial_design)
    ev = rep.evaluation
    initial = {
        "measures": measures(ev),
        "max_active": rep.max_active,
        "ever_active": rep.ever_active,
        "n_points": int(rep.active.shape[1]),
    }
    print(f"initial design: {ev.outcome}, S02 {ev.steps}, {rep.max_active} fields at once")
    comparisons = [measures(evaluate_design(scene, d)) for d in cfg.comparisons]
    draw_design(scene, ev, out.path("fig18.png"), "10-DOF design, 10 x 40 cm (paper Fig. 18b)")
    draw_coar(ev, rep.active, out.path("coar.png"))

    store = out.path("search.sqlite")
    for suffix in ("", "-journal", "-wal", "-shm"):  # a fresh run, not a resumed one
        Path(f"{store}{suffix}").unlink(missing_ok=True)
    db = ResultStore(store)
    try:
        with ProcessPoolBackend(cfg.workers) as backend:
            result = heuristic_search(
                scene, search_settings, backend=backend, store=db, progress=False
            )
            search = summarize(result)
            print(f"full search: {search['tested']} tested, successes {search['successes_by_dof']}")
            chain = reduce_dof(scene, cfg, backend, db)
            print(f"reduced chain: {chain['final_dof']} DOF after {chain['tested']} evaluations")
    finally:
        db.close()
    ranked = result.ranked()
    initial["P"] = next((x.score for x in ranked if x.record.seq == 0), None)
    ranked_table = result.to_markdown(top=cfg.top)

    final = tuple(chain["final"])
    final_ev = evaluate_design(scene, final, record=True)
    draw_design(
        scene,
        final_ev,
        out.path("fewest_dof.png"),
        f"fewest DOF found: {final_ev.dof} DOF {format_design(final)} cm",
    )
    summary = {
        "initial": initial,
        "comparisons": comparisons,
        "search": search,
        "chain": chain,
        "fewest_dof_drawn": measures(final_ev),
    }
    out.write_json("summary.json", summary)
    out.write_report(
        "Hyper-redundant design (paper section 7, Fig. 18) and DOF reduction",
        report_sections(cfg, initial, comparisons, search, ranked_table, chain),
    )
    return summary


def main(argv: list[str] | None = None) -> dict[str, Any]:
    """Parse the command line, run, and print where the outputs went."""
    parser = experiment_parser(NAME, __doc__)
    args = parser.parse_args(argv)
    cfg = dataclasses.replace(QUICK if args.quick else HyperredundantConfig(), workers=args.workers)
    out = Output.from_args(NAME, args)
    summary = run(cfg, out, argv)
    print(f"outputs in {out.dir} ({out.elapsed():.0f} s)")
    return summary


if __name__ == "__main__":
    main()
