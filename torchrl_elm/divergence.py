"""A solve that diverged or overflowed, reported as a numerical failure with the settings to change.

The closed-form solve itself cannot fail on valid input (the ridge keeps every system positive
definite), but fitted-Q iterations can grow without bound — ``γ`` near 1 with a tiny ridge
extrapolates Q beyond any reward — until the targets or β overflow, and huge features overflow
the Gram. :func:`numerical_failure` names what went wrong, the conditioning of the systems and
the settings that control it.

Examples:
    >>> from torchrl_elm.config import load_config
    >>> from torchrl_elm.modules import LstsqHead
    >>> head = LstsqHead(in_features=2, out_features=1, ridge=1e-3)
    >>> _ = head.accumulate(torch.tensor([[1.0, 0.0], [0.0, 1e-3]]), torch.ones(2, 1))
    >>> err = numerical_failure("targets overflowed", head, load_config(), frames=40)
    >>> str(err).split(";")[0]
    'numerical failure at 40 frames: targets overflowed'
"""

from __future__ import annotations

import math

import torch

from torchrl_elm.config import TrainConfig
from torchrl_elm.errors import NumericalFailure
from torchrl_elm.modules import LstsqHead


class Diverged(ArithmeticError):
    """A learner's update produced non-finite numbers; the training loop turns it into a NumericalFailure."""


def condition_estimate(head: LstsqHead, ridge: float) -> float:
    """The largest condition number over the head's regularised systems ``G/n + λI`` (inf if overflowed)."""
    gram = head.gram.double()
    if not torch.isfinite(gram).all():
        return math.inf
    n = max(float(head.total_weight), 1.0)
    system = gram / n + ridge * torch.eye(gram.shape[-1], dtype=gram.dtype)
    eig = torch.linalg.eigvalsh(system)
    return float((eig[..., -1] / eig[..., 0].clamp_min(1e-300)).max())


def numerical_failure(cause: str, head: LstsqHead, cfg: TrainConfig, *, frames: int,
                      checkpoint_frames: int | None = None, resume_dir: str | None = None) -> NumericalFailure:
    """The NumericalFailure of a solve at ``frames``: cause, conditioning and the settings to change."""
    try:
        cond = condition_estimate(head, cfg.ridge)
        conditioning = ("the Gram matrix overflowed (the features are too large: standardize: true, or "
                        "smaller inputs)" if math.isinf(cond) else f"condition estimate {cond:.2e} at ridge={cfg.ridge:g}")
    except Exception as err:  # the estimate is a diagnosis, never a second failure
        conditioning = f"no condition estimate ({type(err).__name__})"
    advice = (f"raise ridge (e.g. --set ridge={cfg.ridge * 100:g}), or lower gamma (now {cfg.gamma:g}) or "
              f"bellman_iterations (now {cfg.bellman_iterations})")
    return NumericalFailure(f"numerical failure at {frames} frames: {cause}; {conditioning}; {advice}",
                            frames=frames, checkpoint_frames=checkpoint_frames, resume_dir=resume_dir)
