"""The ``torchrl-elm`` command line: ``train`` an agent, ``eval`` a checkpoint, ``plot`` runs.

Exit codes: 0 done; 2 bad input (one line on stderr, nothing written); 1 an internal failure
after a run started (a bug, a diverging solve, a full disk), with the unfinished run kept for
``--resume``; 128 + N when signal N (SIGINT 2, SIGTERM 15) stopped a run after checkpointing it;
141 when the reader of stdout went away (``torchrl-elm eval | head``).

Examples:
    torchrl-elm train --env torchrl_elm/Maze-v0 --model helm --frames 5000 --out runs/maze
    torchrl-elm train --resume runs/maze
    torchrl-elm eval --checkpoint runs/maze --episodes 20 --video runs/maze/greedy.gif
    torchrl-elm plot runs/maze runs/maze-seed1 --out runs/maze.png
"""

from __future__ import annotations

import argparse
import json
import logging
import os
import sys
import traceback
from collections.abc import Sequence

from torchrl_elm import __version__
from torchrl_elm.config import ConfigError, TrainConfig, load_config
from torchrl_elm.errors import NumericalFailure, TrainingFailed, TrainingInterrupted, resume_hint
from torchrl_elm.models import MODELS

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
    train = sub.add_parser("train", help="train an agent and write summary.json, config.yaml, checkpoint.pt")
    train.add_argument("--env", help="Gymnasium id, e.g. torchrl_elm/Maze-v0 or CartPole-v1")
    train.add_argument("--from-pixels", action="store_true", default=None, help="observe env.render() frames")
    train.add_argument("--obs-key", help="observation key the encoder reads")
    train.add_argument("--model", choices=list(MODELS), help="feature extractor: " + "; ".join(
        f"{m.name}: {m.summary}" for m in MODELS.values()))
    train.add_argument("--frames", type=int, help="total environment frames")
    train.add_argument("--seed", type=int, help="seed of env, encoder and exploration")
    train.add_argument("--num-envs", type=int, help="envs stepped together (batched policy and encoder)")
    train.add_argument("--threshold", type=float, help="eval return counted as solved (default: env spec)")
    train.add_argument("--stop-on-solve", action="store_true", default=None, help="stop once solved")
    train.add_argument("--out", help="output folder")
    train.add_argument("--logger", choices=("csv", "tensorboard", "wandb", "none"))
    train.add_argument("--device", choices=("cpu", "cuda"))
    train.add_argument("--config", help="YAML file of TrainConfig fields (a recipe)")
    train.add_argument("--set", dest="overrides", action="append", default=[], metavar="KEY=VALUE",
                       help="override any config field, e.g. --set ridge=0.01 --set model_kwargs.num_features=512")
    train.add_argument("--resume", metavar="DIR",
                       help="continue the unfinished (interrupted or killed) run of run folder DIR with its own config")
    evaluate = sub.add_parser("eval", help="evaluate a checkpoint greedily on the run's final (held-out) evaluation seeds")
    evaluate.add_argument("--checkpoint", required=True, help="run folder or checkpoint.pt")
    evaluate.add_argument("--episodes", type=int, help="number of episodes (default: the run's eval_episodes)")
    evaluate.add_argument("--video", help="write the first episode to FILE.gif or FILE.mp4")
    plot = sub.add_parser("plot", help="learning curves (eval return, success rate) of run folders into a PNG")
    plot.add_argument("runs", nargs="+", metavar="RUN_DIR", help="run folders (seeds of one env+model are averaged)")
    plot.add_argument("--out", default="learning_curves.png", help="PNG path (default: learning_curves.png)")
    plot.add_argument("--x", choices=("frames", "seconds", "both"), default="both",
                      help="x axis: environment frames, training seconds (log scale) or both (default)")
    return parser


_RESUME_ALONE = ("env", "from_pixels", "obs_key", "model", "frames", "seed", "num_envs", "threshold",
                 "stop_on_solve", "out", "logger", "device", "config")


def _train(args: argparse.Namespace) -> int:
    """Trains through :class:`torchrl_elm.Agent`, the Python API's code path."""
    from torchrl_elm.agent import Agent

    if args.resume is not None:
        given = [f"--{name.replace('_', '-')}" for name in _RESUME_ALONE if getattr(args, name) is not None]
        given += ["--set"] if args.overrides else []
        if given:
            raise ConfigError(f"--resume continues the run with its own config: drop {', '.join(given)}")
        agent = Agent.resume(args.resume)
    else:
        agent = Agent(_config(args))
    with agent:
        summary = agent.learn().summary
    print(json.dumps(summary, indent=2))
    print(f"results: {summary['out']}/summary.json, config.yaml, checkpoint.pt")
    return 0


def _config(args: argparse.Namespace) -> TrainConfig:
    """The TrainConfig of ``train``'s options: ``--config``, then the flags, then ``--set``."""
    return load_config(
        args.config,
        args.overrides,
        env=args.env,
        from_pixels=args.from_pixels,
        obs_key=args.obs_key,
        model=args.model,
        frames=args.frames,
        seed=args.seed,
        num_envs=args.num_envs,
        threshold=args.threshold,
        stop_on_solve=args.stop_on_solve,
        out=args.out,
        logger=args.logger,
        device=args.device,
    )


def _eval(args: argparse.Namespace) -> int:
    from torchrl_elm.agent_io import evaluate_checkpoint

    if args.episodes is not None and args.episodes < 1:
        raise ConfigError(f"--episodes must be >= 1, got {args.episodes}")
    result = evaluate_checkpoint(args.checkpoint, episodes=args.episodes, video=args.video)
    print(json.dumps(result, indent=2))
    return 0


def _plot(args: argparse.Namespace) -> int:
    from torchrl_elm.plots import plot_runs

    print(plot_runs(args.runs, args.out, x=args.x))
    return 0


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
    args = _parser().parse_args(argv)
    _library_logs_to_stderr()
    try:
        code = {"train": _train, "eval": _eval, "plot": _plot}[args.command](args)
        sys.stdout.flush()
        return code
    except BrokenPipeError:
        return _stdout_gone()
    except TrainingInterrupted as err:
        _error(f"interrupted: {err}; {resume_hint(err)}")
        return 128 + err.signum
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
