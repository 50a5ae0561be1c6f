"""A batch's progress and scores as arrays equal the objective's scalar functions, lane by lane."""

from __future__ import annotations

import numpy as np

from agents.setup.batch import progress_many, scores_many
from agents.setup.objective import progress_along, trial_score
from armbox_gym.core.types import Outcome
from armbox_gym.sim.evaluation import LaneResult
from armbox_gym.sim.scene_arrays import SceneVariants


def test_progress_and_scores_of_many_lanes_equal_the_scalar_ones() -> None:
    rng = np.random.default_rng(5)
    rows, routes = [], []
    for poles, subgoals in ((0, 4), (2, 3), (5, 6), (1, 1)):  # with and without a route
        targets = rng.uniform(-50, 50, (poles + subgoals, 2))
        rows.append((np.zeros((5, 3)), targets, poles, 10.0, np.array([1.0, 0.0, 1.0, 0.0])))
        routes.append((targets, poles))
    variants = SceneVariants.stack(rows)
    outcomes = list(Outcome)
    lanes, index = [], []
    for _ in range(400):
        v = int(rng.integers(len(rows)))
        n_total = len(routes[v][0])
        lanes.append(LaneResult(
            outcomes[int(rng.integers(len(outcomes)))], int(rng.integers(0, n_total + 1)),
            float(rng.uniform(0, 80)), int(rng.integers(0, 80)), float(rng.uniform(0, 2)),
        ))  # fmt: skip
        index.append(v)
    start = rng.uniform(-60, 60, (len(lanes), 2))
    prog = progress_many(variants, np.array(index), 2.5, lanes, start)
    scores = scores_many(lanes, prog)
    for j, (lane, v) in enumerate(zip(lanes, index, strict=True)):
        want = progress_along(routes[v][0], routes[v][1], 2.5, lane, start[j])
        assert prog[j] == want  # bit for bit
        assert scores[j] == trial_score(lane, want, None, 0.0)
    assert len(set(prog.tolist())) > 100  # not all 0 or 1
