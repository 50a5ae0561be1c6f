"""The ``armbox`` command line: scenes, designs, searches, and RL agents.

It lists scenes, shows a design, searches, re-ranks and exports; ``train`` and ``evaluate``
run SB3 agents (the ``rl`` extra, :mod:`agents.rl`).

Every error a user can cause (unknown scene, malformed design, bad weights, missing database,
bad agent config, missing extra) prints one clear line on stderr and exits with status 2; an
interrupted search exits 130. Torch and SB3 are imported only by ``train`` and ``evaluate``.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import NoReturn

DEFAULT_DB = "armbox-results.sqlite"


class CliError(Exception):
    """A user error: printed as one line, exit status 2."""


class _Parser(argparse.ArgumentParser):
    """An argument parser whose usage errors are one ``armbox: error:`` line, like the rest.

    argparse's default prints the usage block and ``PROG: error: ...`` and exits; here the error
    becomes a :class:`CliError`, so :func:`main` prints it as one line and returns 2.
    """

    def error(self, message: str) -> NoReturn:
        sub = self.prog.removeprefix("armbox").strip()
        where = f" (see armbox {sub + ' ' if sub else ''}--help)"
        raise CliError(" ".join(message.split()) + where)


def _design(text: str) -> tuple[float, ...]:
    """Parse ``"100,110,75,60,50"`` (cm) into a design."""
    try:
        values = tuple(float(v) for v in text.replace(" ", "").split(",") if v != "")
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"design must be comma-separated link lengths in cm, e.g. 100,110,75,60,50; "
            f"got {text!r}"
        ) from None
    if not values:
        raise argparse.ArgumentTypeError("design is empty")
    for i, v in enumerate(values):
        if not math.isfinite(v) or v < 0:
            raise argparse.ArgumentTypeError(
                f"design link {i + 1} is {v}: lengths must be finite and >= 0 cm"
            )
    return values


def _weights(text: str) -> dict[str, float]:
    """Parse ``"dof=2,coar=1"`` into eq. (25) weights."""
    from armbox_gym.core.metrics import SCORE_COLUMNS

    out: dict[str, float] = {}
    for item in filter(None, text.split(",")):
        key, sep, value = item.partition("=")
        key = key.strip()
        if not sep or key not in SCORE_COLUMNS:
            raise argparse.ArgumentTypeError(
                f"weights are name=value pairs with names from {', '.join(SCORE_COLUMNS)}; "
                f"got {item!r}"
            )
        try:
            out[key] = float(value)
        except ValueError:
            raise argparse.ArgumentTypeError(f"weight {key!r} must be a number") from None
        if not math.isfinite(out[key]):
            raise argparse.ArgumentTypeError(f"weight {key!r} must be finite")
    return out


def _int_at_least(minimum: int) -> Callable[[str], int]:
    """An argparse type: a whole number >= ``minimum``."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a whole number, got {text!r}") from None
        if value < minimum:
            raise argparse.ArgumentTypeError(f"expected a number >= {minimum}, got {value}")
        return value

    return parse


_positive_int = _int_at_least(1)
_nonnegative_int = _int_at_least(0)


def _load(scene_arg: str):
    from armbox_gym.scene.library import SceneError, list_scenes, load_scene

    try:
        return load_scene(scene_arg)
    except SceneError as exc:
        raise CliError(str(exc)) from None
    except (FileNotFoundError, KeyError, ValueError) as exc:
        raise CliError(
            f"unknown scene {scene_arg!r} ({exc}); shipped scenes: {', '.join(list_scenes())}"
        ) from None


def _check_design(scene, design: tuple[float, ...] | None) -> tuple[float, ...]:
    if design is None:
        return tuple(scene.initial_design)
    if len(design) != len(scene.initial_design):
        raise CliError(
            f"scene {scene.name!r} has {len(scene.initial_design)} links; "
            f"the design has {len(design)}"
        )
    if not any(v > 0 for v in design):
        raise CliError("the design has no non-zero link")
    return design


def _fmt(v: float, digits: int = 2) -> str:
    return "-" if v is None or (isinstance(v, float) and math.isnan(v)) else f"{v:.{digits}f}"


# --------------------------------------------------------------------------- commands


def cmd_scenes(args: argparse.Namespace) -> int:
    """List the shipped scenes with their initial designs."""
    from armbox_gym.scene.library import list_scenes, load_scene

    for name in list_scenes():
        s = load_scene(name)
        design = ", ".join(f"{v:g}" for v in s.initial_design)
        print(f"{name:16s} {len(s.initial_design):2d} links ({design}) cm  {s.description}")
    return 0


def cmd_show(args: argparse.Namespace) -> int:
    """Evaluate one design and draw it."""
    from armbox_gym.sim.evaluation import evaluate_design

    scene = _load(args.scene)
    design = _check_design(scene, args.design)
    ev = evaluate_design(scene, design, record=True)
    print(
        f"{scene.name} {design}: {ev.outcome} ({ev.message}); S02 {ev.steps}, "
        f"R02 {_fmt(ev.joint_displacement)} rad, COAR02 {_fmt(ev.coar)}, "
        f"w12 {_fmt(ev.manipulability)}, DOF {ev.dof}"
    )
    out = args.out or f"{scene.name}.png"
    try:
        from armbox_gym.render.figures import draw_evaluation
    except ImportError as exc:  # pragma: no cover - depends on extras
        raise CliError(str(exc)) from None
    draw_evaluation(scene, ev, out)
    print(f"picture: {out}")
    return 0


def cmd_search(args: argparse.Namespace) -> int:
    """Run (or resume) the heuristic search and print the ranked table."""
    from agents.backends import make_backend
    from agents.heuristic_search import SearchSettings, heuristic_search
    from agents.store import StoreError

    scene = _load(args.scene)
    design = _check_design(scene, args.design)
    if args.reduce_link is not None and not 1 <= args.reduce_link <= len(design):
        raise CliError(f"--reduce-link must be 1..{len(design)}, got {args.reduce_link}")
    try:
        settings = SearchSettings(
            step=args.step,
            min_length=args.min_length,
            reduce_link=None if args.reduce_link is None else args.reduce_link - 1,
            budget=args.budget,
        )
    except ValueError as exc:
        raise CliError(str(exc)) from None
    try:
        backend = make_backend(args.backend, workers=args.workers, address=args.address)
    except (ImportError, ValueError) as exc:
        raise CliError(str(exc)) from None
    try:
        with backend:
            result = heuristic_search(
                scene,
                settings,
                backend=backend,
                store=args.db,
                resume=args.resume,
                progress=not args.quiet,
                initial_design=design,
            )
    except StoreError as exc:
        raise CliError(str(exc)) from None
    ok = len(result.successes())
    print(
        f"\n{scene.name}: {len(result.records)} designs tested, {ok} succeeded, "
        f"{len(result.minor_hits())} minor hits ({result.stop_reason}); results in {args.db}"
    )
    if ok:
        print(result.to_markdown(weights=args.weights, top=args.top), end="")
        _write_outputs(scene, result, args)
    return 0


def _write_outputs(scene, result, args: argparse.Namespace) -> None:
    """Table (Markdown, CSV) and gallery of the best designs beside the database."""
    stem = Path(args.db).with_suffix("")
    md, csv = f"{stem}-{scene.name}.md", f"{stem}-{scene.name}.csv"
    Path(md).write_text(result.to_markdown(weights=args.weights))
    result.to_csv(csv, weights=args.weights)
    print(f"table: {md}, {csv}")
    try:
        from armbox_gym.render.figures import draw_gallery
        from armbox_gym.sim.evaluation import evaluate_design
    except ImportError:  # pragma: no cover - depends on extras
        return
    best = result.ranked(weights=args.weights, top=min(args.top or 8, 8))
    evals = [evaluate_design(scene, r.record.design, record=True) for r in best]
    gallery = f"{stem}-{scene.name}-gallery.png"
    draw_gallery(scene, evals, gallery, scores=[r.score for r in best])
    print(f"gallery: {gallery}")


def _open_result(args: argparse.Namespace):
    from agents.heuristic_search import load_result
    from agents.store import StoreError

    if not Path(args.db).exists():
        raise CliError(f"no results database at {args.db}")
    try:
        return load_result(args.db, args.run)
    except (StoreError, ValueError, LookupError) as exc:
        raise CliError(str(exc)) from None


def cmd_select(args: argparse.Namespace) -> int:
    """Re-rank a search's successful designs with eq. (25)."""
    result = _open_result(args)
    if not result.successes():
        raise CliError(f"run {result.run_id} in {args.db} has no successful design")
    print(result.to_markdown(weights=args.weights, top=args.top), end="")
    return 0


def cmd_export(args: argparse.Namespace) -> int:
    """Write a search's table as Markdown or CSV (stdout or --out)."""
    result = _open_result(args)
    if args.format == "md":
        text = result.to_markdown(weights=args.weights, top=args.top)
    else:
        text = result.to_csv(None, weights=args.weights, top=args.top)
    if args.out:
        Path(args.out).write_text(text)
        print(f"wrote {args.out}")
    else:
        sys.stdout.write(text)
    return 0


def cmd_calibrate(args: argparse.Namespace) -> int:
    """Search field strengths for the initial design; write a tuned copy of the scene."""
    try:
        from armbox_gym.sim.calibrate import calibrate
    except ImportError as exc:
        raise CliError(f"calibrate is not available in this installation ({exc})") from None

    scene = _load(args.scene)
    design = _check_design(scene, args.design)
    out = args.out or f"{scene.name}-calibrated.toml"
    try:
        result = calibrate(scene, design, out=out, progress=not args.quiet)
    except ValueError as exc:
        raise CliError(str(exc)) from None
    print(result.report() if hasattr(result, "report") else result)
    return 0


def _rl():
    """``agents.rl`` with the ``rl`` extra importable, else a one-line CliError."""
    from agents import rl

    try:
        import sb3_contrib  # noqa: F401
        import stable_baselines3  # noqa: F401
        import torch  # noqa: F401
    except ImportError as exc:
        raise CliError(f"{rl.RL_MISSING} ({exc})") from None
    return rl


def _one_line(exc: BaseException) -> str:
    return " ".join(str(exc).split())


def cmd_train(args: argparse.Namespace) -> int:
    """Train an SB3 agent from a hyperparameter file; save model, config and Monitor logs."""
    rl = _rl()
    try:
        config = rl.resolve_config(
            args.env_id, args.algo, args.config, timesteps=args.timesteps, seed=args.seed
        )
    except (rl.ConfigError, ImportError) as exc:
        raise CliError(_one_line(exc)) from None
    out = Path(args.out or f"runs/{config.algo}-{config.env_id}-seed{config.seed}")
    print(
        f"training {config.algo} on {config.env_id} {config.env_kwargs} for "
        f"{config.n_timesteps} steps, seed {config.seed}, into {out}"
    )
    try:
        agent = rl.train(config, out=out, progress=not args.quiet, tensorboard_log=args.tensorboard)
    except ImportError as exc:
        raise CliError(_one_line(exc)) from None
    curve = rl.training_curve(out)
    tail = curve["returns"][-20:]
    last = f"; mean return of the last {tail.size} episodes {tail.mean():.2f}" if tail.size else ""
    print(
        f"trained {agent.model.num_timesteps} steps in {agent.train_seconds:.1f} s, "
        f"{curve['returns'].size} episodes{last}; saved {out}"
    )
    return 0


def cmd_evaluate(args: argparse.Namespace) -> int:
    """Evaluate a saved agent over seeded episodes."""
    rl = _rl()
    try:
        agent = rl.load_agent(args.model)
    except rl.ConfigError as exc:
        raise CliError(_one_line(exc)) from None
    r = rl.evaluate_agent(
        agent, n_episodes=args.episodes, seed=args.seed, deterministic=not args.stochastic
    )
    cfg = agent.config
    print(
        f"{cfg.algo} on {cfg.env_id} {cfg.env_kwargs}, {r['episodes']} episodes from seed "
        f"{args.seed}: reward {r['mean_reward']:.2f} +- {r['std_reward']:.2f}, success "
        f"{r['success_rate']:.0%}, mean length {r['mean_length']:.1f} steps"
    )
    if "crash_rate" in r:
        print(
            f"crashes {r['crash_rate']:.0%}, timeouts {r['timeout_rate']:.0%}; over completed "
            f"episodes: S02 {_fmt(r['s02'], 1)} steps, R02 {_fmt(r['r02'])} rad, "
            f"COAR02 {_fmt(r['coar02'])}"
        )
    return 0


# --------------------------------------------------------------------------- parser


def build_parser() -> argparse.ArgumentParser:
    """The argument parser of ``armbox``."""
    p = _Parser(
        prog="armbox",
        description="Rapid-prototype redundant planar arms for enclosed spaces (cm, rad).",
    )
    sub = p.add_subparsers(dest="command", required=True)

    sub.add_parser("scenes", help="list the shipped scenes").set_defaults(func=cmd_scenes)

    s = sub.add_parser("show", help="evaluate one design and draw its test trajectory")
    s.add_argument("scene", help="a shipped scene's name or a scene file")
    s.add_argument("--design", type=_design, help="link lengths in cm, e.g. 100,110,75,60,50")
    s.add_argument("--out", help="PNG to write (default SCENE.png)")
    s.set_defaults(func=cmd_show)

    s = sub.add_parser("search", help="the paper's heuristic design search")
    s.add_argument("scene", help="a shipped scene's name or a scene file")
    s.add_argument("--design", type=_design, help="initial design, cm (default: the scene's)")
    s.add_argument("--step", type=float, default=10.0, help="cm moved per permutation")
    s.add_argument("--min-length", type=float, default=0.0, help="shortest link, cm (0: DOF)")
    s.add_argument("--reduce-link", type=int, help="reduced search: take length from link K")
    s.add_argument("--budget", type=_positive_int, help="maximum number of evaluations")
    s.add_argument("--workers", type=_positive_int, default=os.cpu_count() or 1)
    s.add_argument("--backend", choices=("local", "ray"), default="local")
    s.add_argument("--address", help="Ray cluster address (default: a local Ray)")
    s.add_argument("--db", default=DEFAULT_DB, help=f"results database (default {DEFAULT_DB})")
    s.add_argument("--resume", action="store_true", help="continue an interrupted search")
    s.add_argument("--weights", type=_weights, help="eq. (25) weights, e.g. dof=2,coar=1")
    s.add_argument("--top", type=_positive_int, default=10, help="rows of the summary table")
    s.add_argument("--quiet", action="store_true", help="no progress bar")
    s.set_defaults(func=cmd_search)

    for name, func, helptext in (
        ("select", cmd_select, "re-rank a finished search with eq. (25)"),
        ("export", cmd_export, "export a search's table"),
    ):
        s = sub.add_parser(name, help=helptext)
        s.add_argument("db", help="results database")
        s.add_argument("--run", type=_positive_int, help="run id (default: the latest)")
        s.add_argument("--weights", type=_weights, help="eq. (25) weights, e.g. dof=2,coar=1")
        s.add_argument("--top", type=_positive_int, help="keep the best K designs")
        if name == "export":
            s.add_argument("--format", choices=("md", "csv"), default="md")
            s.add_argument("--out", help="file to write (default stdout)")
        s.set_defaults(func=func)

    s = sub.add_parser("calibrate", help="tune the repelling fields for the initial design")
    s.add_argument("scene", help="a shipped scene's name or a scene file")
    s.add_argument("--design", type=_design, help="design to calibrate for, cm")
    s.add_argument("--out", help="scene file to write (default SCENE-calibrated.toml)")
    s.add_argument("--quiet", action="store_true", help="no progress bar")
    s.set_defaults(func=cmd_calibrate)

    s = sub.add_parser("train", help="train an RL agent (the rl extra)")
    s.add_argument("env_id", help="ArmBox-v0 or ArmBoxDesign-v0")
    s.add_argument("--config", help="hyperparameter file, TOML or YAML (default: the shipped)")
    s.add_argument("--algo", help="ppo, sac or maskable_ppo (default: the env's)")
    s.add_argument("--timesteps", type=_nonnegative_int, help="env steps (default: the file's)")
    s.add_argument("--seed", type=_nonnegative_int, default=0, help="seed (default 0)")
    s.add_argument("--out", help="folder to save into (default runs/ALGO-ENV-seedS)")
    s.add_argument("--tensorboard", help="TensorBoard log folder (needs tensorboard)")
    s.add_argument("--quiet", action="store_true", help="no progress bar")
    s.set_defaults(func=cmd_train)

    s = sub.add_parser("evaluate", help="evaluate a saved RL agent over seeded episodes")
    s.add_argument("model", help="the folder armbox train wrote (or its model.zip)")
    s.add_argument("--episodes", type=_positive_int, default=10, help="episodes (default 10)")
    s.add_argument("--seed", type=_nonnegative_int, default=0, help="first episode's seed")
    s.add_argument(
        "--stochastic", action="store_true", help="sample actions (seeded) instead of the mean"
    )
    s.set_defaults(func=cmd_evaluate)
    return p


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``armbox`` console script."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
        if getattr(args, "backend", None) == "local":
            args.backend = "process" if args.workers > 1 else "serial"
        return int(args.func(args))
    except CliError as exc:
        print(f"armbox: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("armbox: interrupted; rerun with --resume to continue", file=sys.stderr)
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
