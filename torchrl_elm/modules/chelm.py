"""CH-ELM: a frozen pre-trained CNN trunk followed by H-ELM on its flattened output."""

from __future__ import annotations

import copy
import math
import os
from collections.abc import Sequence
from typing import Any

import torch
from tensordict.utils import NestedKey
from torch import Tensor, nn

from torchrl_elm.modules.base import FeatureModule, iter_batches
from torchrl_elm.modules.conv_trunk import ConvTrunk
from torchrl_elm.modules.helm import FitData, HELMEncoder, flat_fit_batch, require_reiterable


def freeze_as_buffers(module: nn.Module) -> nn.Module:
    """Turns every parameter of ``module`` (in place) into a buffer of the same name.

    The state_dict keys are unchanged, the tensors follow ``.to()``, and ``parameters()`` becomes
    empty, so no optimiser or TorchRL target updater will touch them.
    """
    for mod in module.modules():
        for name, p in list(mod._parameters.items()):
            del mod._parameters[name]
            if p is not None:
                mod.register_buffer(name, p.detach())
    return module


class CHELMEncoder(FeatureModule):
    """A frozen CNN trunk (pre-trained elsewhere, never updated here) followed by H-ELM.

    The trunk is deep-copied (the caller's module is left alone), its parameters become buffers
    and it stays in eval mode even after ``.train()`` (BatchNorm/Dropout keep inference
    behaviour). Its output is flattened and fed to an :class:`HELMEncoder`, which ``fit_`` fits
    on the trunk features of the fit data.

    The trunk can be any ``nn.Module`` mapping ``(N, C, H, W)`` to any ``(N, ...)`` (e.g. the
    ``nn.Sequential`` of convs of a trained DQN), a :class:`FeatureModule` read by its ``encode``
    (a :class:`~torchrl_elm.modules.keypoints.SpatialSoftArgmax` keypoint layer), or a path to
    weights of a :class:`ConvTrunk`
    (see :meth:`from_state_dict`; ``ConvTrunk.save`` and
    :func:`~torchrl_elm.modules.conv_trunk.pretrain_conv_trunk` produce them). No weights are
    downloaded.

    Args:
        trunk: an ``nn.Module``, or a path to a ConvTrunk weights file.
        in_shape: ``(C, H, W)`` of the input images.
        helm: HELMEncoder keyword arguments (``in_shape`` is filled in), or an HELMEncoder whose
            flattened ``in_shape`` equals the trunk's output size; defaults to HELMEncoder's.
        trunk_kwargs: ConvTrunk arguments when ``trunk`` is a path to a plain state_dict.
        seed: H-ELM seed when ``helm`` is not an instance.
        in_key: input key.
        out_key: output key.

    Examples:
        >>> import torch
        >>> from torch import nn
        >>> from torchrl_elm.modules.chelm import CHELMEncoder
        >>> trunk = nn.Sequential(nn.Conv2d(1, 4, 3), nn.ReLU())
        >>> enc = CHELMEncoder(trunk=trunk, in_shape=(1, 8, 8),
        ...                    helm=dict(hidden_sizes=(16,), num_features=32))
        >>> enc = enc.fit_(torch.rand(64, 1, 8, 8))
        >>> enc.encode(torch.rand(3, 1, 8, 8)).shape
        torch.Size([3, 32])
        >>> list(enc.parameters())
        []
    """

    def __init__(
        self,
        *,
        trunk: nn.Module | str | os.PathLike,
        in_shape: Sequence[int],
        helm: HELMEncoder | dict[str, Any] | None = None,
        trunk_kwargs: dict[str, Any] | None = None,
        seed: int = 0,
        in_key: NestedKey = "observation",
        out_key: NestedKey = "hidden",
    ) -> None:
        super().__init__(in_shape=in_shape, in_key=in_key, out_key=out_key, image=True)
        if isinstance(trunk, (str, os.PathLike)):
            kwargs = {"in_channels": self.in_shape[0], **(trunk_kwargs or {})}
            trunk = ConvTrunk.load(trunk, **kwargs)
        elif isinstance(trunk, nn.Module):
            trunk = copy.deepcopy(trunk)
        else:
            raise TypeError(f"trunk must be an nn.Module or a path, got {type(trunk).__name__}")
        self.trunk = freeze_as_buffers(trunk).eval()
        ref = next(self.trunk.buffers(), None)
        with torch.no_grad():
            probe = self._apply_trunk(
                torch.zeros(1, *self.in_shape, device=ref.device if ref is not None else None)
            )
        if not isinstance(probe, Tensor) or probe.ndim < 2 or probe.shape[0] != 1:
            raise ValueError(
                f"trunk must map (N, *in_shape) to an (N, ...) tensor, got {type(probe).__name__} "
                f"{tuple(getattr(probe, 'shape', ()))} for N=1"
            )
        self.trunk_out_shape = tuple(probe.shape[1:])
        feat = math.prod(self.trunk_out_shape)
        if isinstance(helm, HELMEncoder):
            if math.prod(helm.in_shape) != feat:
                raise ValueError(
                    f"helm.in_shape={helm.in_shape} does not match the trunk output "
                    f"{self.trunk_out_shape} ({feat} values)"
                )
            self.helm = helm
        elif helm is None or isinstance(helm, dict):
            kwargs = dict(helm or {})
            if "in_shape" in kwargs:
                raise ValueError("do not pass in_shape in helm kwargs: it is the trunk output size")
            kwargs.setdefault("seed", seed)
            self.helm = HELMEncoder(in_shape=feat, **kwargs)
        else:
            raise TypeError(f"helm must be an HELMEncoder, a dict of its kwargs or None, got {type(helm).__name__}")

    @classmethod
    def from_state_dict(
        cls,
        path: str | os.PathLike,
        *,
        in_shape: Sequence[int],
        trunk_kwargs: dict[str, Any] | None = None,
        **kwargs: Any,
    ) -> CHELMEncoder:
        """Builds a :class:`ConvTrunk` from a weights file and wraps it; see ``ConvTrunk.load``.

        Raises:
            FileNotFoundError: if ``path`` does not exist.
            ValueError: if the weights do not match the ConvTrunk built from ``trunk_kwargs``.
        """
        return cls(trunk=os.fspath(path), in_shape=in_shape, trunk_kwargs=trunk_kwargs, **kwargs)

    @property
    def out_features(self) -> int:
        """Size of the H-ELM output."""
        return self.helm.out_features

    @property
    def fitted(self) -> bool:
        """Whether the H-ELM part has been fitted."""
        return bool(self.helm.fitted)

    def train(self, mode: bool = True) -> CHELMEncoder:
        super().train(mode)
        self.trunk.eval()  # frozen: BatchNorm/Dropout always in inference mode
        return self

    def _apply_trunk(self, x: Tensor) -> Tensor:
        """The trunk on ``(N, C, H, W)``: a :class:`FeatureModule` (keypoints) by ``encode``, else called."""
        return self.trunk.encode(x) if isinstance(self.trunk, FeatureModule) else self.trunk(x)

    def trunk_features(self, x: Tensor) -> Tensor:
        """Flattened trunk output of a ``(N, C, H, W)`` float tensor."""
        x = x.to(self.helm.final_random.dtype)
        return self._apply_trunk(x).reshape(x.shape[0], -1)

    def _encode_flat(self, x: Tensor) -> Tensor:
        if not self.fitted:
            raise RuntimeError(f"{type(self).__name__} is not fitted: call fit_(data) first")
        return self.helm.encode(self.trunk_features(x))

    @torch.no_grad()
    def fit_(self, data: FitData) -> CHELMEncoder:
        """Fits the H-ELM on the trunk features of ``data`` (one batch or a re-iterable).

        Raises:
            TypeError: if ``data`` is a one-shot iterator or generator.
            ValueError: on empty data, a wrong trailing shape or NaN/inf values.
        """
        require_reiterable(data)
        like = self.helm.final_random

        def batches():
            for b in iter_batches(data):
                yield self.trunk_features(flat_fit_batch(self, b, like=like))

        self.helm.fit_stream_(batches)
        return self
