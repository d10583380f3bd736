"""LstsqQLoss: closed-form (fitted) Q-learning for value networks that end in an LstsqHead."""

from __future__ import annotations

import contextlib
from collections.abc import Iterable
from dataclasses import dataclass
from typing import Literal, NamedTuple

import torch
from tensordict import TensorDict, TensorDictBase
from tensordict.nn import TensorDictModuleBase, TensorDictSequential
from tensordict.utils import NestedKey
from torch import Tensor, nn
from torchrl.modules import QValueActor
from torchrl.modules.tensordict_module.common import ensure_tensordict_compatible
from torchrl.objectives import LossModule, ValueEstimators
from torchrl.objectives.value import TD0Estimator

from torchrl_elm.distributed import gram_summed_over_ranks
from torchrl_elm.modules.lstsq_head import LstsqHead

LstsqMode = Literal["fitted_q", "online"]

SOLVE_CHUNK_ROWS = 1 << 16
"""Rows per chunk of a solve over cached features (bounds the temporaries of the targets)."""


class _Chunk(NamedTuple):
    """Cached features and transition data of one chunk of the solve data."""

    features: Tensor
    next_features: Tensor
    action: Tensor
    transition: TensorDictBase  # reward / done / terminated (+ steps_to_next_obs), flat


def _find_head(network: nn.Module) -> LstsqHead:
    heads = [m for m in network.modules() if isinstance(m, LstsqHead)]
    if len(heads) != 1:
        raise ValueError(f"value_network must contain exactly one LstsqHead, found {len(heads)}")
    if not heads[0].per_output:
        raise ValueError("LstsqQLoss needs an LstsqHead built with per_output=True (statistics per action)")
    return heads[0]


def _feature_network(network: nn.Module, head: LstsqHead) -> TensorDictModuleBase:
    """The modules in front of ``head`` (the encoder), or the whole network if they cannot be split."""
    for module in network.modules():
        if isinstance(module, TensorDictSequential) and head in list(module.module):
            stages = list(module.module)[: list(module.module).index(head)]
            if stages:
                return TensorDictSequential(*stages)
    return network


class LstsqQLoss(LossModule):
    """Q-learning whose output weights β are solved in closed form instead of by gradients.

    ``solve_(data)`` forms the regression target of each taken action,
    ``y = r + γ(1 − terminated)·max_a′ Q_target(s′, a′)`` (``double_dqn``: the target head
    evaluated at the online head's argmax), through TorchRL's TD(0) estimator — so time-limit
    truncation bootstraps and only true termination masks — accumulates the per-action normal
    equations in the head and solves β. The target head is a frozen copy of β (``target_beta``),
    synced every ``target_update_interval`` solves (TorchRL's ``HardUpdate`` only tracks
    parameters that require grad, so the sync lives here).

    Modes (ELM_SPEC §5.5):
      * ``"fitted_q"``: ``data`` is the whole replay (or a large sample of it). The statistics are
        rebuilt from it, then ``bellman_iterations`` rounds of targets → solve → target sync run
        on the same features, reusing one factorisation of each action's Gram matrix.
      * ``"online"``: ``data`` is a new batch; the statistics decay by ``decay`` and the batch is
        added, then one solve.

    Features are frozen once the encoder is fitted, so they can be computed once per transition:
    :meth:`cache_features_` writes them into a batch (under the head's input key, for ``td`` and
    ``td["next"]``) before it goes into the replay buffer, and every later solve reads them
    instead of re-running the encoder on the pixels. Data that holds both is used as is.

    ``forward(td)`` is pure: it returns ``loss_td`` (mean squared TD error of the taken actions
    under the target head), ``td_error_rmse``, ``q_mean`` and ``target_mean``, and changes neither
    the input nor any weight.

    Args:
        value_network: a ``QValueActor`` (or module writing ``action_value``) whose last stage is
            a ``per_output`` :class:`LstsqHead`.
        gamma: discount of the default TD(0) estimator (0 for bandit-like tasks).
        double_dqn: double-Q targets.
        advantage_learning: α of Baird's advantage learning (Bellemare et al. 2016, "Increasing
            the action gap"), in ``[0, 1)``: each target becomes
            ``y − α·(max_b Q_target(s, b) − Q_target(s, a))``, which widens the gap between the
            best action and the others while keeping the greedy policy of the fixed point
            optimal, so smaller errors of the fitted Q reorder fewer actions. 0: plain Q-learning.
        mode: ``"fitted_q"`` or ``"online"``.
        bellman_iterations: fitted-Q rounds per :meth:`solve_` (``"fitted_q"`` only).
        bellman_tol: stop a solve's rounds early once one moves β by less than this fraction
            of its norm (None: always ``bellman_iterations``). A solve that follows a small
            change of the data starts near its fixed point, so on a large replay it needs few
            rounds; ``bellman_rounds`` holds how many the last solve ran.
        target_update_interval: solves between target syncs.
        decay: statistics decay per online solve, in (0, 1].
        chunk_size: rows per forward pass when computing features.
        action_space: passed to TorchRL when ``value_network`` is not a ``QValueActor``.
        all_reduce_stats: data-parallel fitted-Q: each rank's :meth:`solve_` gets its share of
            the transitions; the Gram is summed over ``torch.distributed`` ranks for the solve
            (the head keeps this rank's own, see
            :func:`~torchrl_elm.distributed.gram_summed_over_ranks`) and the targets at every
            round, so every rank solves the β of one process fed all the shares. A no-op
            without a process group; ``"fitted_q"`` only.

    Examples:
        >>> from tensordict.nn import TensorDictSequential
        >>> from torchrl.data import OneHot
        >>> from torchrl_elm.modules import LstsqHead, RandomFeatures
        >>> net = QValueActor(TensorDictSequential(
        ...     RandomFeatures(in_shape=4, num_features=32, seed=0),
        ...     LstsqHead(in_features=32, out_features=2, per_output=True)), spec=OneHot(2))
        >>> loss = LstsqQLoss(net, gamma=0.9)
        >>> data = TensorDict({"observation": torch.randn(64, 4),
        ...     "action": torch.nn.functional.one_hot(torch.randint(0, 2, (64,)), 2).bool(),
        ...     "next": {"observation": torch.randn(64, 4), "reward": torch.randn(64, 1),
        ...              "done": torch.zeros(64, 1, dtype=torch.bool),
        ...              "terminated": torch.zeros(64, 1, dtype=torch.bool)}}, batch_size=[64])
        >>> metrics = loss.solve_(data)
        >>> sorted(loss(data).keys())
        ['loss_td', 'q_mean', 'target_mean', 'td_error_rmse']
    """

    @dataclass
    class _AcceptedKeys:
        """Configurable tensordict keys.

        Attributes:
            value_target: where the estimator writes targets. Defaults to ``"value_target"``.
            value: the chosen action value. Defaults to ``"chosen_action_value"``.
            action_value: all action values. Defaults to ``"action_value"``.
            action: the taken action (index or one-hot). Defaults to ``"action"``.
            reward: reward, under ``"next"``. Defaults to ``"reward"``.
            done: done flag, under ``"next"``. Defaults to ``"done"``.
            terminated: termination flag, under ``"next"``. Defaults to ``"terminated"``.
            steps_to_next_obs: multi-step discount exponent. Defaults to ``"steps_to_next_obs"``.
        """

        value_target: NestedKey = "value_target"
        value: NestedKey = "chosen_action_value"
        action_value: NestedKey = "action_value"
        action: NestedKey = "action"
        reward: NestedKey = "reward"
        done: NestedKey = "done"
        terminated: NestedKey = "terminated"
        steps_to_next_obs: NestedKey = "steps_to_next_obs"

    tensor_keys: _AcceptedKeys
    default_keys = _AcceptedKeys
    default_value_estimator = ValueEstimators.TD0
    out_keys = ["loss_td", "td_error_rmse", "q_mean", "target_mean"]

    def __init__(
        self,
        value_network: QValueActor | nn.Module,
        *,
        gamma: float = 0.99,
        double_dqn: bool = False,
        advantage_learning: float = 0.0,
        mode: LstsqMode = "fitted_q",
        bellman_iterations: int = 5,
        bellman_tol: float | None = None,
        target_update_interval: int = 1,
        decay: float = 0.99,
        chunk_size: int = 2048,
        action_space: str | None = None,
        all_reduce_stats: bool = False,
    ) -> None:
        super().__init__()
        if mode not in ("fitted_q", "online"):
            raise ValueError(f"mode must be 'fitted_q' or 'online', got {mode!r}")
        if all_reduce_stats and mode != "fitted_q":
            # Online statistics decay and then sum: summing them whole would count the other
            # ranks' past batches again at every solve; only each batch's share may be summed.
            raise ValueError("all_reduce_stats=True needs mode='fitted_q' (online mode is not data-parallel yet)")
        self.all_reduce_stats = bool(all_reduce_stats)
        if not 0.0 <= gamma <= 1.0:
            raise ValueError(f"gamma must be in [0, 1], got {gamma!r}")
        if not 0.0 < decay <= 1.0:
            raise ValueError(f"decay must be in (0, 1], got {decay!r}")
        for name, value in (
            ("bellman_iterations", bellman_iterations),
            ("target_update_interval", target_update_interval),
            ("chunk_size", chunk_size),
        ):
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ValueError(f"{name} must be a positive int, got {value!r}")
        self.value_network = ensure_tensordict_compatible(
            module=value_network, wrapper_type=QValueActor, action_space=action_space
        )
        self.head = _find_head(self.value_network)
        self.gamma = float(gamma)
        self.double_dqn = bool(double_dqn)
        if not 0.0 <= advantage_learning < 1.0:
            raise ValueError(f"advantage_learning must be in [0, 1), got {advantage_learning!r}")
        self.advantage_learning = float(advantage_learning)
        self.mode = mode
        self.bellman_iterations = bellman_iterations
        if bellman_tol is not None and not (isinstance(bellman_tol, (int, float)) and 0 < bellman_tol < 1):
            raise ValueError(f"bellman_tol must be None or in (0, 1), got {bellman_tol!r}")
        self.bellman_tol = None if bellman_tol is None else float(bellman_tol)
        self.target_update_interval = target_update_interval
        self.decay = float(decay)
        self.chunk_size = chunk_size
        self.register_buffer("target_beta", self.head.beta.detach().clone())
        self.register_buffer("num_solves", torch.zeros((), dtype=torch.long))
        self.bellman_rounds = 0  # rounds the last fitted-Q solve ran
        self.make_value_estimator()  # eagerly, so that state_dict keys do not depend on first use

    # ------------------------------------------------------------------ TorchRL plumbing
    def _forward_value_estimator_keys(self, **kwargs) -> None:
        if self._value_estimator is not None:
            self._value_estimator.set_keys(
                value_target=self.tensor_keys.value_target,
                value=self.tensor_keys.value,
                reward=self.tensor_keys.reward,
                done=self.tensor_keys.done,
                terminated=self.tensor_keys.terminated,
                steps_to_next_obs=self.tensor_keys.steps_to_next_obs,
            )

    def make_value_estimator(self, value_type: ValueEstimators | type | None = None, **hyperparams) -> LstsqQLoss:
        """Builds the target estimator; only TD(0) fits the closed-form solve."""
        if value_type is None:
            value_type = self.default_value_estimator
        if isinstance(value_type, ValueEstimators):
            if value_type is not ValueEstimators.TD0:
                raise ValueError(f"LstsqQLoss supports TD(0) targets only, got {value_type}")
            value_type = TD0Estimator
        if isinstance(value_type, type):
            hyperparams = {"gamma": self.gamma, "value_network": None} | hyperparams
        super().make_value_estimator(value_type, **hyperparams)
        self._forward_value_estimator_keys()
        return self

    @property
    def features_key(self) -> NestedKey:
        return self.head.in_keys[0]

    @property
    def _feature_network(self) -> TensorDictModuleBase:
        # Built on use rather than stored: a stored copy would register the encoder twice.
        return _feature_network(self.value_network, self.head)

    # ------------------------------------------------------------------ targets
    def sync_target_(self) -> None:
        """Copies the online β into the target head."""
        self.target_beta.copy_(self.head.beta)

    def _features(self, tensordict: TensorDictBase) -> Tensor:
        """The head's input features of ``tensordict``, from the modules in front of the head."""
        out = self._feature_network(tensordict.clone(False))
        return out.get(self.features_key)

    def cache_features_(self, tensordict: TensorDictBase) -> TensorDictBase:
        """Writes the head's input features of ``td`` and ``td["next"]`` into ``td``, in place.

        Call it on each batch before it is stored, once the encoder is fitted (frozen); solves
        then skip the encoder. Each observation is encoded at most once, by the modules in front
        of the head (never the head or the argmax):

        * features the policy already wrote while collecting (the key is present) are kept;
        * ``s′`` of one step is ``s`` of the next step along the last batch dim (a collector's
          time dim) whenever the two observations are equal, so only the observations that end
          an episode or the batch are encoded for ``td["next"]``.

        Returns ``tensordict``.

        Examples:
            >>> from tensordict.nn import TensorDictSequential
            >>> from torchrl.data import OneHot
            >>> from torchrl_elm.modules import LstsqHead, RandomFeatures
            >>> net = QValueActor(TensorDictSequential(
            ...     RandomFeatures(in_shape=4, num_features=8, seed=0),
            ...     LstsqHead(in_features=8, out_features=2, per_output=True)), spec=OneHot(2))
            >>> obs = torch.randn(4, 4)  # one trajectory: s′ of step t is s of step t + 1
            >>> td = TensorDict({"observation": obs[:3], "next": {"observation": obs[1:]}}, batch_size=[3])
            >>> LstsqQLoss(net).cache_features_(td)["next", "hidden"].shape
            torch.Size([3, 8])
        """
        key = self.features_key
        if not tensordict.ndim:
            row = self.cache_features_(tensordict.unsqueeze(0))
            tensordict.set(key, row.get(key)[0])
            tensordict.set(("next", key), row.get(("next", key))[0])
            return tensordict
        with torch.no_grad():
            features = tensordict.get(key, None)
            if features is None:
                features = self._encode(tensordict)
            next_td = tensordict.get("next")
            # s′ of step t is s of step t + 1 unless the episode (or the batch) ended at t.
            follows = torch.zeros(tensordict.shape, dtype=torch.bool, device=features.device)
            follows[..., :-1] = True
            for obs in self._feature_network.in_keys:
                same = tensordict[..., 1:].get(obs) == next_td[..., :-1].get(obs)
                follows[..., :-1] &= same.flatten(tensordict.ndim).all(-1) if same.ndim > tensordict.ndim else same
            next_features = torch.empty_like(features)
            next_features[..., :-1, :] = features[..., 1:, :]
            if (~follows).any():
                next_features[~follows] = self._encode(next_td[~follows])
        tensordict.set(key, features)
        tensordict.set(("next", key), next_features)
        return tensordict

    def _encode(self, tensordict: TensorDictBase) -> Tensor:
        """Features of a batch of any shape, computed ``chunk_size`` rows at a time."""
        flat = tensordict.reshape(-1)
        if not flat.numel():
            return torch.empty(*tensordict.shape, self.head.in_features)
        chunks = [self._features(flat[i : i + self.chunk_size]) for i in range(0, flat.numel(), self.chunk_size)]
        return torch.cat(chunks).reshape(*tensordict.shape, -1)

    def _cached_or_computed(self, chunk: TensorDictBase) -> tuple[Tensor, Tensor]:
        key = self.features_key
        features, next_features = chunk.get(key, None), chunk.get(("next", key), None)
        if features is None or next_features is None:
            features, next_features = self._features(chunk), self._features(chunk.get("next"))
        return features, next_features

    def _chunks(self, data: TensorDictBase | Iterable[TensorDictBase], rows: int) -> Iterable[TensorDictBase]:
        batches = [data] if isinstance(data, TensorDictBase) else data
        for batch in batches:
            if not isinstance(batch, TensorDictBase):
                raise TypeError(f"solve data must be TensorDicts, got {type(batch).__name__}")
            flat = batch.reshape(-1)
            for start in range(0, flat.shape[0], rows):
                yield flat[start : start + rows]

    def _prepare_chunk(self, chunk: TensorDictBase) -> _Chunk:
        keys = self.tensor_keys
        for key in (keys.action, ("next", keys.reward), ("next", keys.done)):
            if chunk.get(key, None) is None:
                raise KeyError(f"solve data lacks the key {key!r} (present: {list(chunk.keys(True, True))})")
        transition = TensorDict(batch_size=chunk.batch_size, device=chunk.device)
        for key in (keys.reward, keys.done, keys.terminated):
            if chunk.get(("next", key), None) is not None:
                transition.set(("next", key), chunk.get(("next", key)))
        if chunk.get(keys.steps_to_next_obs, None) is not None:
            transition.set(keys.steps_to_next_obs, chunk.get(keys.steps_to_next_obs))
        with torch.no_grad():
            features, next_features = self._cached_or_computed(chunk)
        return _Chunk(features, next_features, self._action_index(chunk.get(keys.action), features), transition)

    def _action_index(self, action: Tensor, features: Tensor) -> Tensor:
        if action.shape == (*features.shape[:-1], self.head.out_features) and self.head.out_features > 1:
            # One-hot from TorchRL. QValueModule marks every tied maximum; the env executes the
            # first one (OneHot.to_numpy takes the argmax), so that is the action taken.
            action = action.to(torch.long).argmax(-1)
        return self.head.action_index(action, features.shape[:-1])

    def _targets(self, chunk: _Chunk) -> Tensor:
        """TD(0) targets ``(N,)`` of the taken actions under the target head."""
        q_next = self.head.predict(chunk.next_features, beta=self.target_beta)
        if self.double_dqn:
            greedy = self.head.predict(chunk.next_features).argmax(-1, keepdim=True)
            next_value = q_next.gather(-1, greedy)
        else:
            next_value = q_next.max(-1, keepdim=True).values
        transition = chunk.transition.clone(False)
        reward = transition.get(("next", self.tensor_keys.reward))
        target = self.value_estimator.value_estimate(transition, next_value=next_value.to(reward.dtype)).reshape(-1)
        if self.advantage_learning:
            q_now = self.head.predict(chunk.features, beta=self.target_beta)
            gap = q_now.max(-1).values - q_now.gather(-1, chunk.action[:, None])[:, 0]
            target = target - self.advantage_learning * gap.to(target.dtype)
        return target

    # ------------------------------------------------------------------ loss and solve
    def _metrics(self, chunks: list[_Chunk]) -> TensorDict:
        errors, qs, targets = [], [], []
        for chunk in chunks:
            q = self.head.predict(chunk.features)
            y = self._targets(chunk)
            errors.append(y - q.gather(-1, chunk.action[:, None])[:, 0].to(y.dtype))
            qs.append(q.reshape(-1))
            targets.append(y)
        err = torch.cat(errors)
        mse = (err.double() ** 2).mean()
        return TensorDict(
            loss_td=mse.float(),
            td_error_rmse=mse.sqrt().float(),
            q_mean=torch.cat(qs).mean().float(),
            target_mean=torch.cat(targets).mean().float(),
        )

    def forward(self, tensordict: TensorDictBase) -> TensorDictBase:
        """TD-error metrics of ``tensordict`` under the current heads; pure, no weight changes."""
        with torch.no_grad():
            return self._metrics([self._prepare_chunk(c) for c in self._chunks(tensordict, self._solve_rows(tensordict))])

    def solve_(self, data: TensorDictBase | Iterable[TensorDictBase], *, gram_kept: bool = False) -> TensorDict:
        """Closed-form update of β from ``data`` (see the class docstring); returns metrics.

        With ``gram_kept=True`` (``"fitted_q"`` only) the head's Gram statistics already hold
        exactly ``data``'s transitions — kept in step with a replay buffer by
        :meth:`add_transitions_` / :meth:`forget_transitions_`, as
        :class:`~torchrl_elm.gram_replay.GramTrackedReplay` does — so only the targets are
        accumulated: a solve then costs O(N·L·A) for the targets instead of O(N·L²) for the Gram.
        """
        if gram_kept and self.mode != "fitted_q":
            raise ValueError("gram_kept=True needs mode='fitted_q' (online mode decays its statistics)")
        with torch.no_grad():
            chunks = [self._prepare_chunk(c) for c in self._chunks(data, self._solve_rows(data))]
            if not chunks:
                raise ValueError("solve_ got no transitions")
            head = self.head
            if self.mode == "fitted_q":
                if not gram_kept:
                    head.reset_stats()
                    for c in chunks:
                        head.add_rows_(c.features, action=c.action)
                with gram_summed_over_ranks(head.stats) if self.all_reduce_stats else contextlib.nullcontext():
                    self._bellman_rounds(chunks)
            else:
                head.decay_stats_(self.decay)
                for c in chunks:
                    head.accumulate(c.features, self._targets(c), action=c.action)
                self._solve_and_maybe_sync()
            metrics = self._metrics(chunks)
            if self.mode == "fitted_q":
                metrics.set("bellman_rounds", torch.tensor(float(self.bellman_rounds)))
            return metrics

    def _bellman_rounds(self, chunks: list[_Chunk]) -> None:
        """Fitted-Q's rounds of targets → solve → target sync over rows whose Gram is in the head."""
        head = self.head
        self.bellman_rounds = 0
        while self.bellman_rounds < self.bellman_iterations:
            self.bellman_rounds += 1
            previous = head.beta.clone()
            head.reset_targets_()
            for c in chunks:
                head.accumulate(c.features, self._targets(c), action=c.action, targets_only=True)
            if self.all_reduce_stats:
                head.all_reduce_stats_(part="targets")
            self._solve_and_maybe_sync()
            if self.bellman_tol is not None and self._converged(previous):
                break

    def add_transitions_(self, tensordict: TensorDictBase) -> None:
        """Adds the transitions' features to their actions' Gram statistics (no targets).

        For a replay whose Gram follows its contents (see ``solve_(..., gram_kept=True)``);
        the features must be cached (:meth:`cache_features_`).
        """
        for chunk in self._chunks(tensordict, self._solve_rows(tensordict)):
            features, action = self._features_and_action(chunk)
            self.head.add_rows_(features, action=action)

    def forget_transitions_(self, tensordict: TensorDictBase) -> None:
        """Removes transitions added by :meth:`add_transitions_` (evicted from the replay)."""
        for chunk in self._chunks(tensordict, self._solve_rows(tensordict)):
            features, action = self._features_and_action(chunk)
            self.head.remove_rows_(features, action=action)

    def _features_and_action(self, chunk: TensorDictBase) -> tuple[Tensor, Tensor]:
        features = chunk.get(self.features_key, None)
        if features is None:
            raise KeyError(f"the transitions lack cached features {self.features_key!r}: call cache_features_ first")
        return features, self._action_index(chunk.get(self.tensor_keys.action), features)

    def _solve_rows(self, data: TensorDictBase | Iterable[TensorDictBase]) -> int:
        """Rows per solve chunk: large where features are cached (no encoder pass to bound)."""
        cached = isinstance(data, TensorDictBase) and self.features_key in data.keys(True)
        return max(self.chunk_size, SOLVE_CHUNK_ROWS) if cached else self.chunk_size

    def _converged(self, previous: Tensor) -> bool:
        """Whether a round moved β by less than ``bellman_tol`` of its norm."""
        return float((self.head.beta - previous).norm()) <= self.bellman_tol * float(self.head.beta.norm())

    def _solve_and_maybe_sync(self) -> None:
        self.head.solve_()
        self.num_solves += 1
        if int(self.num_solves) % self.target_update_interval == 0:
            self.sync_target_()
