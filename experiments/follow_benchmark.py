"""The set-up on scene files, labelled by the planner: solved / planner-feasible (issue 24).

For each scene file (default: the 9 benchmark scenes, ``experiments/scenes_new`` and
``experiments/scenes_follow``) and each generated scene named ``FAMILY:LEVEL:SEED``: the
planner's verdict (:func:`agents.plan.plan`, ``--plan-time`` s, seed 0), then
:func:`agents.setup.setup_scene` with the command's defaults under a trial budget (so the table
does not depend on the machine's load; ``--time`` adds a wall-time limit), its own planner off
(under ``route = "auto"`` the plan gives only a verdict). It uses only what ``main`` had before
issue 24's controller work, so the same file runs on both (``PYTHONPATH=<checkout> python
<this file>``) for a before / after table.

Run ``python -m experiments.follow_benchmark [--budget B] [--time T] [--plan-time P] [--out F]
[SCENE ...]``; writes a JSON list of rows to ``--out`` and prints one line per scene. Units: s.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path
from typing import Any

from agents.setup import SetupSettings, setup_scene
from armbox_gym.scene.library import load_scene

HERE = Path(__file__).parent
BENCHMARK = (
    "engine_bay", "duct_30", "duct_60", "duct_90", "cabinet", "car_door", "wing_box", "shaft",
    "oven",
)  # fmt: skip
DEFAULT = (
    [str(HERE / "scenes" / f"{n}.toml") for n in BENCHMARK]
    + sorted(str(p) for p in (HERE / "scenes_new").glob("*.toml"))
    + sorted(str(p) for p in (HERE / "scenes_follow").glob("*.toml"))
)


def load(spec: str) -> Any:
    """A scene file, or a generated scene ``FAMILY:LEVEL:SEED``."""
    if spec.count(":") == 2 and not Path(spec).exists():
        from armbox_gym.scene.generate import generate

        family, level, seed = spec.split(":")
        return generate(family, int(seed), level)
    return load_scene(spec, check_start=False)


def run_one(spec: str, budget: int, time_limit: float | None, plan_time: float) -> dict[str, Any]:
    """One scene's row: the planner's verdict, then the set-up's."""
    scene = load(spec)
    row: dict[str, Any] = {"scene": scene.name, "dof": len(scene.initial_design)}
    try:
        from agents.plan import plan

        verdict = plan(scene, time_limit=plan_time, seed=0)
        row.update(feasible=bool(verdict.found), verdict=str(verdict.verdict))
    except ImportError:  # pragma: no cover - the plan extra
        row.update(feasible=None, verdict="n/a")
    settings = SetupSettings(budget=budget, time_limit=time_limit, seed=0, patience=300, plan=False)
    t = time.perf_counter()
    result = setup_scene(scene, settings=settings)
    first = None if result.first_solved is None else result.trials[result.first_solved]
    ev = result.evaluation
    row.update(
        solved=bool(result.solved),
        trials=len(result.trials),
        seconds=round(time.perf_counter() - t, 1),
        first_trial=None if first is None else first.number,
        outcome=ev.outcome.value,
        message=ev.message,
        progress=round(float(result.best_trial.progress), 3),
        self_avoidance=str(getattr(result.scene, "self_avoidance", None)),
        avoid_points=str(getattr(result.scene, "avoid_points", "paper")),
    )
    return row


def compare(before: list[dict[str, Any]], after: list[dict[str, Any]]) -> str:
    """A markdown table of two runs' rows, scene by scene.

    Planner-feasible where either run's planner found a path or either set-up solved the
    scene (each a proof that a collision-free way exists); solved before and after; the best
    attempts' outcomes.
    """
    old = {r["scene"]: r for r in before}
    lines = [
        "| scene | planner-feasible | before | after | before: best outcome | after: best "
        "outcome |",
        "|---|---|---|---|---|---|",
    ]
    n = feasible = solved_b = solved_a = fb = fa = 0
    for r in after:
        b = old.get(r["scene"])
        if b is None:
            continue
        ok = any(bool(x.get(k)) for x in (r, b) for k in ("feasible", "solved"))
        n += 1
        feasible += ok
        solved_b += bool(b["solved"])
        solved_a += bool(r["solved"])
        fb += ok and bool(b["solved"])
        fa += ok and bool(r["solved"])
        lines.append(
            f"| `{r['scene']}` | {'yes' if ok else 'no path found'} | "
            f"{'**solved**' if b['solved'] else 'no'} | {'**solved**' if r['solved'] else 'no'} | "
            f"{b['outcome']} | {r['outcome']} |"
        )
    lines.append(
        f"| **total** | {feasible}/{n} | {solved_b}/{n} ({fb}/{feasible} feasible) | "
        f"{solved_a}/{n} ({fa}/{feasible} feasible) | | |"
    )
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> list[dict[str, Any]]:
    """Run the table (module docstring)."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument(
        "--compare", nargs=2, type=Path, metavar=("BEFORE", "AFTER"),
        help="print the markdown table of two runs' JSON rows instead of running",
    )  # fmt: skip
    p.add_argument("scenes", nargs="*", default=DEFAULT, help="scene files or FAMILY:LEVEL:SEED")
    p.add_argument("--budget", type=int, default=500, help="set-up trials per scene")
    p.add_argument("--time", type=float, default=None, help="set-up seconds per scene")
    p.add_argument("--plan-time", type=float, default=10.0, help="planner seconds per scene")
    p.add_argument("--out", type=Path, default=None, help="JSON file for the rows")
    args = p.parse_args(argv)
    if args.compare:
        before, after = (json.loads(f.read_text()) for f in args.compare)
        print(compare(before, after))
        return []
    rows = []
    for spec in args.scenes:
        row = run_one(spec, args.budget, args.time, args.plan_time)
        rows.append(row)
        print(json.dumps(row), flush=True)
        if args.out is not None:
            args.out.write_text(json.dumps(rows, indent=1))
    solved = sum(r["solved"] for r in rows)
    feasible = [r for r in rows if r["feasible"]]
    print(
        f"solved {solved}/{len(rows)}; of the planner-feasible "
        f"{sum(r['solved'] for r in feasible)}/{len(feasible)}"
    )
    return rows


if __name__ == "__main__":
    main()
