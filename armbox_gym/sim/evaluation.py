"""Design evaluation: a design's test trajectory under the null-space controller, measured.

:func:`evaluate_design` is one thin wiring of the task
(:class:`~armbox_gym.sim.task.TestTrajectory`, re-exported here): a world shared per scene and
arm size, the task on it, and the paper's controller (eq. 20) choosing every joint velocity; the
``ArmBox-v0`` env is the other wiring.
:func:`evaluate_design_cached` memoises evaluations per process, and :func:`clear_caches` empties
every cache of this module (the evaluations, the shared worlds and the w_max cache).

Units: cm, rad, control steps.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Iterator, Sequence
from contextlib import contextmanager
from functools import lru_cache
from typing import Any, Literal

import numba as nb
import numpy as np

from armbox_gym.core.design_space import normalize
from armbox_gym.core.kinematics import (
    dof,
    max_manipulability,
    reduce_angles,
    reduce_design,
    validate_lengths,
)
from armbox_gym.core.types import Design, Evaluation, FloatArray, Outcome
from armbox_gym.scene.model import Scene
from armbox_gym.sim import codes as col
from armbox_gym.sim.codes import FLOAT_FIELDS, INT_FIELDS, OUTCOME_CODES
from armbox_gym.sim.compiled import (
    format_message,
    run_trajectories,
    run_trajectories_serial,
    run_trajectories_variants,
    run_trajectories_variants_serial,
)
from armbox_gym.sim.scene_arrays import (
    CompiledScene,
    SceneVariants,
    clear_compiled,
    compile_scene,
    variant_rows,
)
from armbox_gym.sim.task import TestTrajectory
from armbox_gym.sim.world import World

__all__ = [
    "EVALUATION_BACKENDS",
    "EVALUATION_ENGINES",
    "EvalBackend",
    "EvalEngine",
    "LaneResult",
    "TestTrajectory",
    "check_reachable",
    "clear_caches",
    "design_max_manipulability",
    "evaluate_design",
    "evaluate_design_cached",
    "evaluate_designs",
    "evaluate_designs_cached",
    "evaluate_variants",
    "evaluate_variants_lazily",
    "resolve_engine",
    "scene_variants",
]

EvalEngine = Literal["compiled", "pymunk"]
"""The evaluation engine, how a design is simulated: ``"compiled"`` (:mod:`armbox_gym.sim.compiled`,
one numba kernel per trajectory) or ``"pymunk"`` (:class:`TestTrajectory` on a pymunk world, the
reference). ("Backend" is the search's executor: serial, process pool or Ray.)"""

EVALUATION_ENGINES: tuple[str, ...] = ("compiled", "pymunk")
"""The names the evaluation functions accept as ``engine``."""

EvalBackend = EvalEngine
"""Deprecated alias of :data:`EvalEngine` (kept for one version)."""

EVALUATION_BACKENDS = EVALUATION_ENGINES
"""Deprecated alias of :data:`EVALUATION_ENGINES` (kept for one version)."""


_WORLDS: dict[tuple[int, str, int], World] = {}


def _shared_world(scene: Scene, n: int) -> World:
    """One pymunk world per scene and arm size, reused by successive evaluations.

    Building a space costs about as much as 30 control steps; a world depends on the design
    only through its number of (non-zero) links, since every step sets the links' endpoints.
    Evaluations in a process run one at a time, so sharing is safe.
    """
    key = (id(scene), scene.source_hash, n)
    world = _WORLDS.get(key)
    if world is None or world.scene is not scene:
        if len(_WORLDS) >= 32:
            _WORLDS.clear()
        world = _WORLDS[key] = World(scene, np.ones(n))
    return world


@lru_cache(maxsize=4096)
def design_max_manipulability(lengths: tuple[float, ...]) -> float:
    """w_max of a (reduced) design by eqs. (31)-(32), cached per design (cm^2)."""
    return max_manipulability(np.array(lengths))[0]


def check_reachable(scene: Scene, lengths: Sequence[float] | FloatArray) -> str | None:
    """Why a design cannot reach the scene's task (a position singularity), or None."""
    return _unreachable(lengths, scene.reach_required())


def _unreachable(lengths: Sequence[float] | FloatArray, need: float) -> str | None:
    """:func:`check_reachable` against a required reach ``need``, cm."""
    total = float(np.sum(lengths))
    if total < need:
        return f"total length {total:g} cm is shorter than the {need:.1f} cm the task needs"
    return None


def resolve_engine(engine: str, backend: str | None = None) -> EvalEngine:
    """The evaluation engine named, from ``engine`` or the deprecated ``backend`` keyword.

    Raises:
        TypeError: when both keywords name different engines.
        ValueError: for an unknown engine.
    """
    if backend is not None:
        warnings.warn(
            "the evaluation keyword `backend` is now `engine` (`backend` is accepted, with this "
            "warning, for one version)",
            DeprecationWarning,
            stacklevel=3,
        )
        if engine != "compiled" and engine != backend:
            raise TypeError(f"engine={engine!r} and backend={backend!r}: give `engine` only")
        engine = backend
    if engine not in EVALUATION_ENGINES:
        raise ValueError(f"unknown engine {engine!r}; choose one of {EVALUATION_ENGINES}")
    return engine  # type: ignore[return-value]


def _loaded(scene: Scene | str) -> Scene:
    if isinstance(scene, Scene):
        return scene
    from armbox_gym.scene.library import load_scene

    return load_scene(scene)


def _checked_angles(
    scene: Scene, angles: Sequence[Sequence[float] | FloatArray] | None, count: int
) -> list[FloatArray]:
    """Each design's start angles (rad): the scene's, or the rows given, checked."""
    n = len(scene.initial_angles)
    if angles is None:
        return [scene.initial_angles] * count
    rows = [np.asarray(a, dtype=np.float64) for a in angles]
    if len(rows) != count:
        raise ValueError(f"angles: {len(rows)} rows for {count} designs")
    for row in rows:
        if row.shape != (n,) or not np.all(np.isfinite(row)):
            raise ValueError(f"angles: each row must be {n} finite angles (rad), got {row}")
    return rows


def _checked_design(scene: Scene, lengths: Sequence[float] | FloatArray) -> FloatArray:
    arr = validate_lengths(lengths)
    if arr.size != len(scene.initial_angles):
        raise ValueError(
            f"scene {scene.name!r} has {len(scene.initial_angles)} links; the design has {arr.size}"
        )
    return arr


def _checked_threads(threads: int | None) -> None:
    """``threads`` is None or an int >= 1 (capped at numba's pool size when used)."""
    if threads is None:
        return
    if isinstance(threads, bool) or not isinstance(threads, int | np.integer) or threads < 1:
        raise ValueError(f"threads must be an int >= 1, got {threads!r}")


@contextmanager
def _numba_threads(threads: int | None) -> Iterator[None]:
    """Numba's thread count set to ``threads`` (at most the pool's size) for the block."""
    if threads is None:
        yield
        return
    _checked_threads(threads)
    before = nb.get_num_threads()
    nb.set_num_threads(min(int(threads), int(nb.config.NUMBA_NUM_THREADS)))  # type: ignore[attr-defined]
    try:
        yield
    finally:
        nb.set_num_threads(before)


def evaluate_designs(
    scene: Scene | str,
    designs: Sequence[Sequence[float] | FloatArray],
    *,
    engine: EvalEngine = "compiled",
    backend: EvalEngine | None = None,
    threads: int | None = None,
    angles: Sequence[Sequence[float] | FloatArray] | None = None,
) -> list[Evaluation]:
    """Evaluate many designs in one call: :func:`evaluate_design` of each, in order.

    With ``engine="compiled"`` the test trajectories run in one numba kernel
    (:func:`armbox_gym.sim.compiled.run_trajectories`), one design per ``prange`` lane on
    numba's threads; the results equal the pymunk reference's (same outcome, steps, event
    times, contacts and message; measures to rounding; see :mod:`armbox_gym.sim.compiled` for
    the one known source of difference, exact ties between walls). ``engine="pymunk"`` runs
    :func:`evaluate_design` on the pymunk world for each.

    Args:
        scene: a :class:`Scene`, a shipped scene's name or a path to a scene file.
        designs: link lengths, cm, each with the scene's number of links; zeros remove DOF.
        engine: ``"compiled"`` or ``"pymunk"``.
        backend: the deprecated name of ``engine`` (a DeprecationWarning; for one version).
        threads: numba threads for the batch (None: numba's current setting; 1 runs the
            serial kernel, as a worker of a process pool should). Results do not depend on it.
        angles: each design's initial joint angles, rad (one row per design, the scene's
            number of links), or None for the scene's ``initial_angles`` (e.g. perturbed start
            poses evaluated in one batch).

    Returns:
        One evaluation per design, in order.

    Raises:
        ValueError: for a malformed design or angles, an unknown scene or engine.
    """
    engine = resolve_engine(engine, backend)
    _checked_threads(threads)
    scene = _loaded(scene)
    arrays = [_checked_design(scene, d) for d in designs]
    return _evaluate(scene, arrays, _checked_angles(scene, angles, len(arrays)), engine, threads)


def _evaluate(
    scene: Scene,
    designs: Sequence[FloatArray],
    starts: Sequence[FloatArray],
    engine: EvalEngine,
    threads: int | None = None,
    *,
    record: bool = False,
) -> list[Evaluation]:
    """The one evaluation path behind the four public functions (designs and starts checked).

    A design too short for the task is UNREACHABLE without a simulation; the others run
    on the pymunk world (``engine="pymunk"``, or ``record``: the compiled kernel keeps no
    trajectory), one :class:`TestTrajectory` under the baseline controller each, or in one
    call of the compiled kernel, serial for one design or ``threads=1``.
    """
    out: list[Evaluation | None] = [None] * len(designs)
    run: list[int] = []
    reduced: list[tuple[FloatArray, FloatArray]] = []
    for k, arr in enumerate(designs):
        why = check_reachable(scene, arr)
        if why is not None:
            design = tuple(float(v) for v in arr)
            out[k] = Evaluation(design, Outcome.UNREACHABLE, 0, dof=dof(arr), message=why)
        elif engine == "pymunk" or record:
            task = TestTrajectory(_shared_world(scene, dof(arr)), arr, starts[k], record=record)
            while not task.done:
                task.step(task.baseline_velocity())
            out[k] = task.result(design_max_manipulability)
        else:
            run.append(k)
            reduced.append(reduce_design(arr, starts[k]))
    if run:
        cs = compile_scene(scene)
        m = max(r[0].size for r in reduced)
        lengths = np.zeros((len(run), m))
        start = np.zeros((len(run), m))
        out_i = np.zeros((len(run), len(INT_FIELDS)), dtype=np.int64)
        out_f = np.zeros((len(run), len(FLOAT_FIELDS)))
        for row, (lens, ang) in enumerate(reduced):
            lengths[row, : lens.size] = lens
            start[row, : ang.size] = ang
            out_i[row, col.DOF] = lens.size
        args = (lengths, start, cs.arrays, cs.params, out_i, out_f)
        if len(run) == 1 or threads == 1:
            run_trajectories_serial(*args)
        else:
            with _numba_threads(threads):
                run_trajectories(*args)
        for row, k in enumerate(run):
            lens = reduced[row][0]
            design = tuple(float(v) for v in designs[k])
            out[k] = _evaluation(cs, design, lens, out_i[row], out_f[row])
    return [e for e in out if e is not None]


def scene_variants(scene: Scene, variants: Sequence[Scene]) -> tuple[SceneVariants, FloatArray]:
    """The variants of scenes that share ``scene``'s geometry, and their reach (cm).

    For :func:`evaluate_variants`: the scenes' :class:`~armbox_gym.sim.scene_arrays.SceneVariants`
    and each one's :meth:`~armbox_gym.scene.model.Scene.reach_required`.

    Raises:
        ValueError: if a variant differs from ``scene`` in more than its fields, poles and
            controller switches (self-avoidance, extra avoidance points).
    """
    cs = compile_scene(scene)
    rows = []
    for v in variants:
        cv = compile_scene(v)
        same = all(
            np.array_equal(getattr(cs.arrays, k), getattr(cv.arrays, k))
            for k in ("wall_a", "wall_b", "wall_n", "wall_t", "boxes", "gate", "base")
        )
        keep = ("max_distance", "first_subgoal", "self_thickness", "self_strength",
                "self_exponent", "avoid_mode")  # fmt: skip
        if not same or any(
            getattr(cs.params, k) != getattr(cv.params, k)
            for k in cs.params._fields
            if k not in keep
        ):
            raise ValueError(
                f"scene {v.name!r} is not a variant of {scene.name!r}: a variant may differ "
                "only in its fields, poles and controller switches"
            )
        rows.append(variant_rows(cv))
    reach = np.array([v.reach_required() for v in variants], dtype=np.float64)
    return SceneVariants.stack(rows), reach


def evaluate_variants(
    scene: Scene,
    variants: SceneVariants,
    reach: Sequence[float] | FloatArray,
    designs: Sequence[Sequence[float] | FloatArray],
    angles: Sequence[Sequence[float] | FloatArray] | FloatArray,
    variant: Sequence[int] | np.ndarray,
    *,
    threads: int | None = None,
) -> list[Evaluation]:
    """The evaluations of :func:`evaluate_variants_lazily` (see there), in order."""
    lanes = evaluate_variants_lazily(
        scene, variants, reach, designs, angles, variant, threads=threads
    )
    return [r.evaluation() for r in lanes]


class LaneResult:
    """A design's kernel row, read as far as asked: what a score needs, the evaluation later.

    Attributes (those of its :class:`Evaluation`): ``outcome``, ``targets_reached``,
    ``target_distance`` (cm), ``contact_steps`` and ``coar`` (NaN unless completed); the whole
    evaluation is built by :meth:`evaluation` (as :func:`evaluate_designs` builds it).
    """

    __slots__ = ("_args", "_ev", "contact_steps", "coar", "outcome", "target_distance",
                 "targets_reached")  # fmt: skip

    def __init__(
        self,
        outcome: Outcome,
        targets_reached: int,
        target_distance: float,
        contact_steps: int,
        coar: float,
    ) -> None:
        self.outcome = outcome
        self.targets_reached = targets_reached
        self.target_distance = target_distance
        self.contact_steps = contact_steps
        self.coar = coar
        self._ev: Evaluation | None = None
        self._args: tuple[Any, ...] = ()

    @classmethod
    def of(cls, ev: Evaluation) -> LaneResult:
        """The result of a ready evaluation."""
        out = cls(ev.outcome, ev.targets_reached, ev.target_distance, ev.contact_steps, ev.coar)
        out._ev = ev
        return out

    def evaluation(self) -> Evaluation:
        """The design's :class:`Evaluation`."""
        if self._ev is None:
            cs, design, lens, out_i, out_f, row = self._args
            self._ev = _evaluation(cs, design, lens, out_i[row], out_f[row])
        return self._ev


def evaluate_variants_lazily(
    scene: Scene,
    variants: SceneVariants,
    reach: Sequence[float] | FloatArray,
    designs: Sequence[Sequence[float] | FloatArray],
    angles: Sequence[Sequence[float] | FloatArray] | FloatArray,
    variant: Sequence[int] | np.ndarray,
    *,
    threads: int | None = None,
) -> list[LaneResult]:
    """Evaluate each design from its start angles in its variant of the scene, in one call.

    Design ``d`` runs in the scene with variant ``variant[d]``'s fields and poles
    (:class:`~armbox_gym.sim.scene_arrays.SceneVariants`; :func:`scene_variants` builds them
    from scenes), in one compiled call
    (:func:`~armbox_gym.sim.compiled.run_trajectories_variants`): the evaluation equals
    :func:`evaluate_designs` of the design in the variant's scene, bit for bit (the same
    kernel on the same arrays). A design repeated in ``designs`` is checked once, so many
    start poses of one design cost little besides their trajectories.

    Args:
        scene: the scene whose walls, gate, base and scalars every variant shares.
        variants: the variants' fields and targets.
        reach: (S,) each variant's required reach (:meth:`Scene.reach_required`), cm.
        designs: link lengths, cm, each with the scene's number of links.
        angles: (D, n) each design's start angles, rad.
        variant: (D,) the variant of each design.
        threads: numba threads (None: numba's setting; 1: the serial kernel).

    Returns:
        One :class:`LaneResult` per design, in order (its :meth:`LaneResult.evaluation` is the
        design's evaluation; :func:`evaluate_variants` returns those).

    Raises:
        ValueError: for a malformed design, angles or variant index.
    """
    _checked_threads(threads)
    count = len(designs)
    starts = np.asarray(angles, dtype=np.float64).reshape(count, -1)
    index = np.asarray(variant, dtype=np.int64).reshape(-1)
    n_var = variants.fields.shape[0]
    if index.size != count or (count and not (0 <= index.min() and index.max() < n_var)):
        raise ValueError(f"variant: need {count} indices in [0, {n_var}), got {index.tolist()}")
    if starts.shape[1] != len(scene.initial_angles) or not np.all(np.isfinite(starts)):
        raise ValueError(f"angles: each row must be {len(scene.initial_angles)} finite angles")
    need = np.asarray(reach, dtype=np.float64)
    checked: dict[tuple[float, ...], tuple[FloatArray, Design, FloatArray]] = {}
    reasons: dict[tuple[tuple[float, ...], int], str | None] = {}
    out: list[LaneResult | None] = [None] * count
    run: list[int] = []
    # a design object given many times is keyed and checked once (by its id, then its key)
    seen: dict[int, tuple[tuple[float, ...], tuple[FloatArray, Design, FloatArray]]] = {}
    verdicts: dict[tuple[int, int], str | None] = {}  # (id of the design, variant)
    lane_keys: list[tuple[float, ...]] = []
    lane_hits: list[tuple[FloatArray, Design, FloatArray]] = []
    one = count > 0 and all(d is designs[0] for d in designs)
    if one:  # one design object in every lane (the set-up's batches): checked once
        key = tuple(float(x) for x in designs[0])
        arr = _checked_design(scene, key)
        lens, _ = reduce_design(arr, np.zeros(arr.size))
        checked[key] = (arr, key, lens)
        lane_keys, lane_hits = [key] * count, [checked[key]] * count
        total = float(np.sum(arr))  # _unreachable's test, its message only where it fails
        why_of = {
            v: _unreachable(arr, float(need[v])) if total < float(need[v]) else None
            for v in np.unique(index).tolist()
        }
        if all(w is None for w in why_of.values()):
            run = list(range(count))
        else:
            for k, v in enumerate(index.tolist()):
                why = why_of[v]
                if why is not None:
                    ev = Evaluation(key, Outcome.UNREACHABLE, 0, dof=dof(arr), message=why)
                    out[k] = LaneResult.of(ev)
                else:
                    run.append(k)
    else:  # each design object keyed and checked once
        for k, (d, v) in enumerate(zip(designs, index.tolist(), strict=True)):
            known = seen.get(id(d))
            if known is None:
                key = tuple(float(x) for x in d)
                hit = checked.get(key)
                if hit is None:
                    arr = _checked_design(scene, key)
                    lens, _ = reduce_design(arr, np.zeros(arr.size))
                    hit = checked[key] = (arr, key, lens)
                known = seen[id(d)] = (key, hit)
            key, hit = known
            lane_keys.append(key)
            lane_hits.append(hit)
            arr = hit[0]
            why = verdicts.get((id(d), v), "")
            if why == "":
                if (key, v) not in reasons:
                    reasons[key, v] = _unreachable(arr, float(need[v]))
                why = verdicts[id(d), v] = reasons[key, v]
            if why is not None:
                ev = Evaluation(hit[1], Outcome.UNREACHABLE, 0, dof=dof(arr), message=why)
                out[k] = LaneResult.of(ev)
            else:
                run.append(k)
    if run:
        cs = compile_scene(scene)
        keys = [lane_keys[k] for k in run]
        m = max(checked[key][2].size for key in dict.fromkeys(keys))
        lengths = np.zeros((len(run), m))
        start = np.zeros((len(run), m))
        out_i = np.zeros((len(run), len(INT_FIELDS)), dtype=np.int64)
        out_f = np.zeros((len(run), len(FLOAT_FIELDS)))
        rows = np.array(run, dtype=np.int64)
        # reduce_design of every start at once, design by design (the same sums, in order)
        groups: dict[tuple[float, ...], list[int]] = {}  # each design's rows, in one pass
        for r, key in enumerate(keys):
            groups.setdefault(key, []).append(r)
        for key, members in groups.items():
            arr, _, lens = checked[key]
            sel = (
                np.arange(len(keys), dtype=np.int64)
                if len(groups) == 1
                else np.array(members, dtype=np.int64)
            )
            lengths[sel, : lens.size] = lens
            start[sel, : lens.size] = reduce_angles(arr, starts[rows[sel]])
            out_i[sel, col.DOF] = lens.size
        kernel_args = (lengths, start, index[rows], cs.arrays, cs.params, variants, out_i, out_f)
        if len(run) == 1 or threads == 1:
            run_trajectories_variants_serial(*kernel_args)
        else:
            with _numba_threads(threads):
                run_trajectories_variants(*kernel_args)
        # the columns a score reads, as Python numbers (see LaneResult.from_row)
        codes = out_i[:, col.OUTCOME].tolist()
        timed = (np.min(out_i[:, [col.T0, col.T1, col.T2]], axis=1) >= 0).tolist()
        reached, contact = out_i[:, col.TARGET].tolist(), out_i[:, col.CONTACT].tolist()
        closest, coar02 = out_f[:, col.CLOSEST].tolist(), out_f[:, col.COAR02].tolist()
        for row, k in enumerate(run):
            _, design, lens = lane_hits[k]
            code = codes[row]
            if code < 0:  # the reference raises: the evaluation built now, for its error
                out[k] = LaneResult.of(_evaluation(cs, design, lens, out_i[row], out_f[row]))
                continue
            lane = LaneResult(
                OUTCOME_CODES[code], reached[row], closest[row], contact[row],
                coar02[row] if _COMPLETED_CODE[code] and timed[row] else math.nan,
            )  # fmt: skip
            lane._args = (cs, design, lens, out_i, out_f, row)  # the rows read when asked
            out[k] = lane
    return [e for e in out if e is not None]


_COMPLETED_CODE = tuple(o.completed for o in OUTCOME_CODES)
"""Whether each outcome code is a completed trajectory (:attr:`Outcome.completed`)."""


def _evaluation(
    cs: CompiledScene, design: Design, lengths: FloatArray, row_i: np.ndarray, row_f: np.ndarray
) -> Evaluation:
    """The :class:`Evaluation` of a kernel row, as :meth:`TestTrajectory.result` builds it."""
    times = tuple(int(row_i[k]) for k in (col.T0, col.T1, col.T2))
    if int(row_i[col.OUTCOME]) < 0:
        raise ValueError(f"need 0 <= t0 <= t1 <= t2, got {times}")
    outcome = OUTCOME_CODES[int(row_i[col.OUTCOME])]
    t0, t1, t2 = (v if v >= 0 else None for v in times)
    common = dict(
        lengths=design,
        outcome=outcome,
        dof=int(lengths.size),
        t0=t0,
        t1=t1,
        t2=t2,
        minor_hits=int(row_i[col.MINOR]),
        max_penetration=float(row_f[col.MAX_PENETRATION]),
        contact_steps=int(row_i[col.CONTACT]),
        targets_reached=int(row_i[col.TARGET]),
        target_distance=float(row_f[col.CLOSEST]),
        message=format_message(cs, int(lengths.size), row_i, float(row_f[col.FASTEST])),
    )
    if not outcome.completed or t0 is None or t1 is None or t2 is None:
        return Evaluation(steps=int(row_i[col.STEPS]), **common)  # type: ignore[arg-type]
    w_max = design_max_manipulability(tuple(float(v) for v in lengths))
    w12 = float(row_f[col.W12])
    return Evaluation(
        steps=t2 - t0,
        joint_displacement=float(row_f[col.R02]),
        coar=float(row_f[col.COAR02]),
        manipulability=w12 / w_max if w_max > 0 else 0.0,
        **common,  # type: ignore[arg-type]
    )


def evaluate_design(
    scene: Scene | str,
    lengths: Sequence[float] | FloatArray,
    *,
    record: bool = False,
    engine: EvalEngine = "compiled",
    backend: EvalEngine | None = None,
    angles: Sequence[float] | FloatArray | None = None,
) -> Evaluation:
    """Run a design's test trajectory under the null-space controller and measure it.

    Args:
        scene: a :class:`Scene`, a shipped scene's name or a path to a scene file.
        lengths: (n,) link lengths, cm, with the scene's number of links; zeros remove DOF.
        record: keep the whole trajectory in ``Evaluation.trajectory``. A recorded evaluation
            always runs on the pymunk world (the compiled kernel keeps no trajectory).
        engine: ``"compiled"`` (default; the compiled kernel on one design) or
            ``"pymunk"`` (:class:`TestTrajectory` on the pymunk world, the reference).
        backend: the deprecated name of ``engine`` (a DeprecationWarning; for one version).
        angles: (n,) initial joint angles, rad; default the scene's ``initial_angles``.

    Returns:
        The evaluation: outcome, S02, R02, COAR02, normalised manipulability, DOF. A design
        that merely fails is an outcome, never an exception.

    Raises:
        ValueError: for malformed lengths (negative, NaN, wrong count), or an unknown scene.
    """
    engine = resolve_engine(engine, backend)
    scene = _loaded(scene)
    arr = _checked_design(scene, lengths)
    start = _checked_angles(scene, None if angles is None else [angles], 1)[0]
    return _evaluate(scene, [arr], [start], engine, record=record)[0]


_CACHE: dict[tuple[str, Design, str], Evaluation] = {}
_CACHE_LIMIT = 200_000


def evaluate_design_cached(
    scene: Scene,
    lengths: Sequence[float],
    *,
    engine: EvalEngine = "compiled",
    backend: EvalEngine | None = None,
) -> Evaluation:
    """:func:`evaluate_design`, memoised per process: a design is never simulated twice.

    The key is the scene's content hash, the normalised design and the engine, so two scenes
    that differ in any setting never share an entry. The design env and the heuristic search
    both evaluate through here (or :func:`evaluate_designs_cached`).
    """
    engine = resolve_engine(engine, backend)
    return _evaluate_cached(scene, [lengths], engine, None)[0]


def evaluate_designs_cached(
    scene: Scene,
    designs: Sequence[Sequence[float]],
    *,
    engine: EvalEngine = "compiled",
    backend: EvalEngine | None = None,
    threads: int | None = None,
) -> list[Evaluation]:
    """:func:`evaluate_designs` through the cache of :func:`evaluate_design_cached`.

    The designs not yet cached are simulated in one batch, as :func:`evaluate_designs` does.
    """
    engine = resolve_engine(engine, backend)
    return _evaluate_cached(scene, designs, engine, threads)


def _evaluate_cached(
    scene: Scene, designs: Sequence[Sequence[float]], engine: EvalEngine, threads: int | None
) -> list[Evaluation]:
    """:func:`_evaluate` of the designs not yet cached (in one call), then every one cached."""
    keys = [(scene.source_hash, normalize(d), str(engine)) for d in designs]
    missing = list(dict.fromkeys(k for k in keys if k not in _CACHE))
    if missing:
        arrays = [_checked_design(scene, k[1]) for k in missing]
        fresh = _evaluate(scene, arrays, [scene.initial_angles] * len(arrays), engine, threads)
        if len(_CACHE) + len(missing) > _CACHE_LIMIT:
            _CACHE.clear()
        _CACHE.update(zip(missing, fresh, strict=True))
        found = dict(zip(missing, fresh, strict=True))
        return [_CACHE.get(k) or found[k] for k in keys]
    return [_CACHE[k] for k in keys]


def clear_caches() -> None:
    """Empty this process's caches: evaluations, shared worlds and w_max per design.

    For a benchmark or a test that must simulate every design afresh; results do not change
    (every cache holds only what it would recompute).
    """
    _CACHE.clear()
    _WORLDS.clear()
    clear_compiled()
    design_max_manipulability.cache_clear()
