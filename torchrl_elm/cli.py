"""The ``torchrl-elm`` command line: ``train`` an agent, ``eval`` a checkpoint, ``plot`` runs,
``bench`` models × seeds side by side.

Exit codes: 0 done; 2 bad input (one line on stderr, nothing written); 1 an internal failure
after a run started (a bug, a diverging solve, a full disk), with the unfinished run kept for
``--resume``, or a ``bench`` whose table is written but where some run failed, or a data-parallel
rank that lost another (a collective timed out); 128 + N when signal N (SIGINT 2, SIGTERM 15) stopped a run after checkpointing it;
141 when the reader of stdout went away (``torchrl-elm eval | head``).

Examples:
    torchrl-elm train --env torchrl_elm/Maze-v0 --model helm --out runs/maze   # the recipe maze_helm
    torchrl-elm train --config object_sorting_lrf --seed 3                     # a recipe by name
    torchrl-elm recipes
    torchrl-elm train --resume runs/maze
    torchrl-elm eval --checkpoint runs/maze --episodes 20 --video runs/maze/greedy.gif
    torchrl-elm eval --checkpoint runs/puzzle --episodes 100 --env-kwarg scramble_depth=8
    torchrl-elm plot runs/maze runs/maze-seed1 --out runs/maze.png
    torchrl-elm bench --task maze --models elm,helm,dqn --seeds 0-4 --jobs 2 --out results/bench-maze
    torchrl-elm bench --render results/bench-maze
"""

from __future__ import annotations

import argparse
import json
import logging
import os
import shlex
import sys
import traceback
from collections.abc import Sequence
from pathlib import Path
from typing import get_args

from torchrl_elm import __version__
from torchrl_elm.bench.plan import DEFAULT_CONFIGS
from torchrl_elm.config import ConfigError, LoggerName, PresetName, TrainConfig, load_config
from torchrl_elm.config_docs import fields_help
from torchrl_elm.errors import (
    CollectiveFailed,
    NumericalFailure,
    TrainingFailed,
    TrainingInterrupted,
    resume_hint,
)
from torchrl_elm.models import MODELS
from torchrl_elm.recipes import (
    RECIPES,
    TIERS,
    config_file,
    default_recipe,
    env_default_recipes,
    recipe_path,
    recipes,
)

EXIT_USAGE = 2
EXIT_INTERNAL = 1
EXIT_BROKEN_PIPE = 141  # 128 + SIGPIPE, what a shell reports for a writer killed by a closed pipe
_USER_ERRORS = (ConfigError, OSError, ImportError, ValueError, TypeError)
"""Raised before a run starts, these are bad input (a path that cannot be read or written
included); failures after a run started arrive as TrainingFailed."""


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="torchrl-elm", description="Closed-form ELM Q-learning on TorchRL.")
    parser.add_argument("--version", action="version", version=f"torchrl-elm {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)
    train = sub.add_parser("train", help="train an agent and write summary.json, config.yaml, checkpoint.pt",
                           description="Train an agent; write summary.json, config.yaml, checkpoint.pt.",
                           epilog=fields_help(), formatter_class=argparse.RawDescriptionHelpFormatter)
    train.add_argument("--env", help="Gymnasium id, e.g. torchrl_elm/Maze-v0 or CartPole-v1")
    train.add_argument("--from-pixels", action="store_true", default=None, help="observe env.render() frames")
    train.add_argument("--obs-key", help="observation key the encoder reads")
    train.add_argument("--preset", choices=get_args(PresetName),
                       help="atari: TorchRL's DQN Atari preprocessing (see the preset field below)")
    train.add_argument("--model", choices=list(MODELS), help="feature extractor: " + "; ".join(
        f"{m.name}: {m.summary}" for m in MODELS.values()))
    train.add_argument("--frames", type=int, help="total environment frames")
    train.add_argument("--seed", type=int, help="seed of env, encoder and exploration")
    train.add_argument("--num-envs", type=int, help="envs stepped together (batched policy and encoder)")
    train.add_argument("--collectors", type=int, help="collector processes stepping their own num_envs envs in "
                                                       "parallel (a batch is split across them)")
    train.add_argument("--threshold", type=float, help="eval return counted as solved (default: env spec)")
    train.add_argument("--stop-on-solve", action="store_true", default=None, help="stop once solved")
    train.add_argument("--out", help="output folder")
    train.add_argument("--logger", choices=get_args(LoggerName))
    train.add_argument("--wandb-project", help="W&B project (default: $WANDB_PROJECT or torchrl_elm)")
    train.add_argument("--wandb-entity", help="W&B entity, a user or team (default: W&B's for your login)")
    train.add_argument("--wandb-group", help="W&B run group")
    train.add_argument("--tags", nargs="+", metavar="TAG", help="W&B run tags")
    train.add_argument("--device", choices=("cpu", "cuda"))
    train.add_argument("--config", help="YAML file of TrainConfig fields, or a shipped recipe's name (torchrl-elm "
                                        "recipes); without it, the recipe of --env and --model when one exists")
    train.add_argument("--no-recipe", action="store_true",
                       help="train the bare TrainConfig defaults, not the recipe of --env/--model (with --config: no effect)")
    train.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                       help="override any config field, e.g. --set ridge=0.01 --set model_kwargs.num_features=512")
    train.add_argument("--resume", metavar="DIR",
                       help="continue the unfinished (interrupted or killed) run of run folder DIR with its own config")
    evaluate = sub.add_parser("eval", help="evaluate a checkpoint greedily on the run's final (held-out) evaluation seeds")
    evaluate.add_argument("--checkpoint", required=True, help="run folder or checkpoint.pt")
    evaluate.add_argument("--episodes", type=int, help="number of episodes (default: the run's eval_episodes)")
    evaluate.add_argument("--video", help="write the first episode to FILE.gif or FILE.mp4")
    evaluate.add_argument("--env-kwarg", dest="env_kwargs", action="append", default=[], metavar="KEY=VALUE",
                          help="score on another setting of the run's env: replaces KEY of the kwargs its "
                               "evaluation envs are made with, e.g. --env-kwarg scramble_depth=8 (repeatable)")
    plot = sub.add_parser("plot", help="learning curves (eval return, success rate) of run folders into a PNG")
    plot.add_argument("runs", nargs="+", metavar="RUN_DIR", help="run folders (seeds of one env+model are averaged)")
    plot.add_argument("--out", default="learning_curves.png", help="PNG path (default: learning_curves.png)")
    plot.add_argument("--x", choices=("frames", "seconds", "both"), default="both",
                      help="x axis: environment frames, training seconds (log scale) or both (default)")
    _add_bench(sub)
    listing = sub.add_parser("recipes", help="list the shipped recipes (tuned configs, by name)")
    listing.add_argument("--env", help="only the recipes of this Gymnasium id")
    listing.add_argument("--tier", choices=TIERS, help="only the recipes of this difficulty tier")
    return parser


def _add_bench(sub) -> None:
    bench = sub.add_parser("bench", help="train recipes × seeds side by side (interleaved); write results.json, "
                                         "results.md (table vs DQN) and curves.png")
    bench.add_argument("--task", help="task whose recipes <TASK>_<MODEL> to run (with --models), e.g. maze")
    bench.add_argument("--models", help="comma-separated models of --task, e.g. elm,helm,lrf,chelm,dqn")
    bench.add_argument("--recipes", help="comma-separated recipe names (torchrl-elm recipes), "
                                         "instead of --task/--models")
    bench.add_argument("--tier", choices=TIERS, help="every shipped recipe of this tier (torchrl-elm recipes "
                                                     "--tier), instead of --task/--models or --recipes")
    bench.add_argument("--configs", default=str(DEFAULT_CONFIGS), help="folder of the recipes (default: %(default)s)")
    bench.add_argument("--seeds", default="0-4", help="training seeds: 0-4, 0,2,5 or 0-2,7 (default: %(default)s)")
    bench.add_argument("--jobs", type=int, default=2, help="runs at a time, one core each (default: %(default)s)")
    bench.add_argument("--out", help="benchmark folder (runs/, results.json, results.md, curves.png)")
    bench.add_argument("--resume", action="store_true",
                       help="continue the benchmark in --out: finished runs are kept, killed ones continued")
    bench.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                       help="config override for every run (the common protocol), e.g. --set frames=20000")
    bench.add_argument("--render", metavar="OUT", help="only rewrite OUT/results.md and OUT/curves.png from "
                                                       "OUT/results.json (trains nothing; probes finished runs "
                                                       "that have no probe, as a stopped benchmark leaves them)")


_RESUME_ALONE = ("env", "from_pixels", "obs_key", "preset", "model", "frames", "seed", "num_envs", "collectors",
                 "threshold", "stop_on_solve", "out", "logger", "wandb_project", "wandb_entity", "wandb_group", "tags",
                 "device", "config")


def _train(args: argparse.Namespace) -> int:
    """Trains through :class:`torchrl_elm.Agent`, the Python API's code path."""
    from torchrl_elm.agent import Agent
    from torchrl_elm.distributed import rank0

    if args.resume is not None:
        given = [f"--{name.replace('_', '-')}" for name in _RESUME_ALONE if getattr(args, name) is not None]
        given += ["--set"] if args.overrides else []
        if given:
            raise ConfigError(f"--resume continues the run with its own config: drop {', '.join(given)}")
        agent = Agent.resume(args.resume)
    else:
        by_pair = args.config is None and not args.no_recipe
        env, model = args.env or TrainConfig.env, args.model or TrainConfig.model
        recipe = default_recipe(env, model) if by_pair else None
        agent = Agent(_config(args, recipe))
        if by_pair and rank0():  # once everything is checked: a bad input stays one line
            _say_what_trains(recipe, agent.config)
    with agent:
        summary = agent.learn().summary
        if not rank0():  # rank 0 reports the run (its summary is every rank's)
            return 0
    print(json.dumps(summary, indent=2))
    print(f"results: {summary['out']}/summary.json, config.yaml, checkpoint.pt")
    return 0


def _say_what_trains(recipe: str | None, config: TrainConfig) -> None:
    """One stderr line for ``train --env E --model M`` without ``--config``: the pair's recipe, or
    that the pair has none and which recipes the env has (silent for an env without recipes)."""
    if recipe is not None:
        print(f"torchrl-elm: training the recipe {recipe} ({recipe_path(recipe)}), the tuned settings of "
              f"{config.env} with {config.model}; flags and --set override it, --no-recipe "
              "trains the bare defaults", file=sys.stderr)
    elif others := env_default_recipes(config.env):
        print(f"torchrl-elm: no recipe trains {config.model} on {config.env}, so this trains the bare defaults; "
              f"the env's recipes at its defaults: {', '.join(others)} (their tables: recipes/README.md)",
              file=sys.stderr)


def _config(args: argparse.Namespace, recipe: str | None = None) -> TrainConfig:
    """The TrainConfig of ``train``'s options: ``--config`` (a file or a recipe name) or else
    ``recipe``, then the flags, then ``--set``."""
    config = config_file(args.config) if args.config is not None else None if recipe is None else recipe_path(recipe)
    return load_config(
        config,
        args.overrides,
        env=args.env,
        from_pixels=args.from_pixels,
        obs_key=args.obs_key,
        preset=args.preset,
        model=args.model,
        frames=args.frames,
        seed=args.seed,
        num_envs=args.num_envs,
        collectors=args.collectors,
        threshold=args.threshold,
        stop_on_solve=args.stop_on_solve,
        out=args.out,
        logger=args.logger,
        wandb_project=args.wandb_project,
        wandb_entity=args.wandb_entity,
        wandb_group=args.wandb_group,
        tags=args.tags,
        device=args.device,
    )


def _recipes(args: argparse.Namespace) -> int:
    shown = [r for r in recipes() if args.env in (None, r.env) and args.tier in (None, r.tier)]
    if not shown:
        of_tier = f" of tier {args.tier}" if args.tier else ""
        raise ConfigError(f"no recipe{of_tier} trains --env {args.env!r}; envs with recipes{of_tier}: "
                          f"{', '.join(sorted({r.env for r in recipes() if args.tier in (None, r.tier)}))}")
    print(f"{'recipe':<34} {'env':<32} {'model':<6} {'tier':<7} {'frames':>7}  settings")
    for r in shown:
        settings = "scored at env defaults: trained by --env/--model alone" if r.is_default else \
            ", ".join(f"{k}={v}" for k, v in r.scored_env_kwargs.items())
        if r.env_kwargs and r.is_default:
            settings += "; trains on " + ", ".join(f"{k}={v}" for k, v in r.env_kwargs.items())
        print(f"{r.name:<34} {r.env:<32} {r.model:<6} {r.tier:<7} {r.frames or '':>7}  {settings}")
    print(f"(files in {RECIPES}; train one with --config NAME)")
    return 0


def _eval(args: argparse.Namespace) -> int:
    from torchrl_elm.agent_io import evaluate_checkpoint

    if args.episodes is not None and args.episodes < 1:
        raise ConfigError(f"--episodes must be >= 1, got {args.episodes}")
    result = evaluate_checkpoint(args.checkpoint, episodes=args.episodes, video=args.video, env_kwargs=args.env_kwargs)
    print(json.dumps(result, indent=2))
    return 0


def _plot(args: argparse.Namespace) -> int:
    from torchrl_elm.plots import plot_runs

    print(plot_runs(args.runs, args.out, x=args.x))
    return 0


def _bench(args: argparse.Namespace, argv: Sequence[str]) -> int:
    from torchrl_elm.bench.plan import load_recipe, parse_list, parse_seeds, task_recipes
    from torchrl_elm.bench.report import render
    from torchrl_elm.bench.runner import BenchSpec, probe_missing, record_missing_curves, run_bench

    if args.render is not None:
        given = [f"--{n}" for n in ("task", "models", "recipes", "tier", "out") if getattr(args, n) is not None]
        if given or args.resume or args.overrides:
            raise ConfigError(f"--render only re-renders an existing benchmark: drop {', '.join(given) or '--resume/--set'}")
        record_missing_curves(args.render)
        probe_missing(args.render, on_probe=lambda folder: print(f"probed {folder}", file=sys.stderr, flush=True))
        for path in render(args.render):
            if path is not None:
                print(path)
        return 0
    if args.out is None:
        raise ConfigError("bench needs --out DIR (or --render DIR)")
    chosen = [f"--{n}" for n in ("task", "recipes", "tier") if getattr(args, n) is not None]
    if len(chosen) != 1:
        raise ConfigError("bench needs one of --recipes NAME,..., --task TASK --models MODEL,... or --tier TIER"
                          + (f"; got {' and '.join(chosen)}" if chosen else ""))
    if args.tier is not None:
        if args.models is not None:
            raise ConfigError("--models goes with --task; --tier runs every recipe of the tier")
        to_run = [load_recipe(r.name) for r in recipes() if r.tier == args.tier]  # the shipped ones
    elif args.task is not None:
        if args.models is None:
            raise ConfigError(f"--task {args.task} needs --models, e.g. --models elm,helm,dqn")
        to_run = task_recipes(args.task, parse_list(args.models, "--models"), args.configs)
    else:
        if args.models is not None:
            raise ConfigError("--models goes with --task; with --recipes name the recipes themselves")
        to_run = [load_recipe(n, args.configs) for n in parse_list(args.recipes, "--recipes")]
    spec = BenchSpec(to_run, parse_seeds(args.seeds), Path(args.out), jobs=args.jobs, overrides=args.overrides,
                     resume=args.resume, command=shlex.join(["torchrl-elm", *argv]))
    results = run_bench(spec, on_run=lambda line: print(line, flush=True))
    for path in render(args.out):
        if path is not None:
            print(path)
    return EXIT_INTERNAL if any(r["status"] != "finished" for r in results["runs"]) else 0


class _Stderr:
    """Writes to whatever ``sys.stderr`` is at the time (a stream fixed once may be closed later)."""

    def write(self, text: str) -> int:
        return sys.stderr.write(text)

    def flush(self) -> None:
        sys.stderr.flush()


def _library_logs_to_stderr() -> None:
    """TorchRL logs to stdout; the commands print their JSON results there, so move it to stderr."""
    import torchrl  # noqa: F401  (sets up the "torchrl" logger)

    for handler in logging.getLogger("torchrl").handlers:
        if isinstance(handler, logging.StreamHandler) and handler.stream in (sys.stdout, sys.__stdout__):
            handler.setStream(_Stderr())


def _error(message: str) -> None:
    print("torchrl-elm: " + " ".join(message.split()), file=sys.stderr)


def _stdout_gone() -> int:
    """The reader of stdout went away: point stdout at /dev/null so the exit flush cannot fail."""
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, sys.stdout.fileno())
    os.close(devnull)
    return EXIT_BROKEN_PIPE


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of ``torchrl-elm`` and ``python -m torchrl_elm``; returns the exit code (module docstring)."""
    argv = list(sys.argv[1:] if argv is None else argv)
    args = _parser().parse_args(argv)
    _library_logs_to_stderr()
    try:
        if args.command == "bench":
            code = _bench(args, argv)
        else:
            code = {"train": _train, "eval": _eval, "plot": _plot, "recipes": _recipes}[args.command](args)
        sys.stdout.flush()
        return code
    except BrokenPipeError:
        return _stdout_gone()
    except TrainingInterrupted as err:
        _error(f"interrupted: {err}; {resume_hint(err)}")
        return 128 + err.signum
    except CollectiveFailed as err:
        _error(f"error: {err}")
        return EXIT_INTERNAL
    except TrainingFailed as err:
        if err.__cause__ is not None and not isinstance(err, NumericalFailure):  # a bug: show where
            traceback.print_exception(err.__cause__, file=sys.stderr)
        # resuming a diverged run with its own settings would diverge again: the message says what to change
        hint = "the finished run in --out is unchanged" if isinstance(err, NumericalFailure) else resume_hint(err)
        _error(f"internal error (not a problem with your input): {err}; {hint}")
        return EXIT_INTERNAL
    except _USER_ERRORS as err:
        _error(f"error: {err}")
        return EXIT_USAGE
    except KeyboardInterrupt:
        _error("interrupted")
        return 130
    except Exception as err:  # a bug outside a run (building it, evaluating a checkpoint): report it
        traceback.print_exc(file=sys.stderr)
        _error(f"internal error (a bug, not a problem with your input): {type(err).__name__}: {err}")
        return EXIT_INTERNAL


if __name__ == "__main__":
    sys.exit(main())
