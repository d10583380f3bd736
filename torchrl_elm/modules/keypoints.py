"""KP-ELM: where random filters respond (spatial soft-argmax keypoints), then a random cosine layer."""

from __future__ import annotations

from collections.abc import Iterable, Sequence

import torch
import torch.nn.functional as F
from tensordict import TensorDictBase
from tensordict.utils import NestedKey
from torch import Tensor

from torchrl_elm.modules.base import FeatureModule, iter_batches
from torchrl_elm.modules.helm import flat_fit_batch
from torchrl_elm.modules.lrf import check_filter_size, zscore_per_image
from torchrl_elm.modules.random_features import (
    RandomFeatures,
    check_positive_float,
    check_positive_int,
    check_seed,
    orthonormalize,
)
from torchrl_elm.modules.standardize import Standardized

_EPS = 1e-6


class SpatialSoftArgmax(FeatureModule):
    """Random conv filters, and for each map the image coordinates where it responds most.

    Each image is z-scored over all its pixels, convolved ("valid") with ``num_maps`` random
    orthonormalised ``filter_size`` x ``filter_size`` filters (1 x 1: random colour directions),
    and each response map is z-scored over its positions. For each map ``c`` and for ``-c`` (a
    filter that a dark object excites and one that a bright object excites are the same filter),
    ``softmax(c / temperature)`` over positions weighs the pixel coordinates, in ``[-1, 1]``
    (``-1`` the left / top pixel centre). The output is ``(x, y)`` of each of the ``2 * num_maps``
    maps: a spatial soft-argmax (Levine et al. 2016's keypoint layer) on frozen random filters, so
    an object's position reaches the next layer as two numbers rather than as which of the pooled
    features it lights up.

    Args:
        in_shape: ``(C, H, W)`` of the input images.
        num_maps: number of random filters.
        filter_size: filter side.
        temperature: softmax temperature, in units of the map's standard deviation over positions
            (small: the single strongest position; large: the map's mean position).
        seed: seed of the generator drawing the filters.
        in_key: input key.
        out_key: output key.

    Examples:
        >>> import torch
        >>> from torchrl_elm.modules.keypoints import SpatialSoftArgmax
        >>> kp = SpatialSoftArgmax(in_shape=(3, 16, 16), num_maps=4, temperature=0.01)
        >>> image = torch.zeros(1, 3, 16, 16)
        >>> image[0, :, 3, 12] = 1.0  # one bright pixel: row 3, column 12
        >>> xy = kp.encode(image).view(8, 2)  # (x, y) of the 4 maps and their negatives
        >>> dot = torch.tensor([12 / 15 * 2 - 1, 3 / 15 * 2 - 1])
        >>> int(torch.isclose(xy, dot, atol=1e-3).all(-1).sum())  # c or -c of each filter finds it
        4
    """

    def __init__(
        self,
        *,
        in_shape: Sequence[int],
        num_maps: int = 16,
        filter_size: int = 1,
        temperature: float = 1.0,
        seed: int = 0,
        in_key: NestedKey = "observation",
        out_key: NestedKey = "hidden",
    ) -> None:
        super().__init__(in_shape=in_shape, in_key=in_key, out_key=out_key, image=True)
        c, h, w = self.in_shape
        self.num_maps = check_positive_int(num_maps, "num_maps")
        self.filter_size = check_filter_size(filter_size, h, w)
        self.temperature = check_positive_float(temperature, "temperature")
        check_seed(seed)
        r, k = self.filter_size, self.num_maps
        gen = torch.Generator().manual_seed(seed)
        weight = orthonormalize(torch.randn(c * r * r, k, generator=gen)).T.reshape(k, c, r, r)
        self.register_buffer("weight", weight)
        rows, cols = h - r + 1, w - r + 1
        ys, xs = torch.meshgrid(torch.linspace(-1, 1, rows), torch.linspace(-1, 1, cols), indexing="ij")
        self.register_buffer("grid", torch.stack([xs.flatten(), ys.flatten()], dim=1))  # (positions, 2)

    @property
    def out_features(self) -> int:
        """``(x, y)`` of ``2 * num_maps`` maps."""
        return 4 * self.num_maps

    def _encode_flat(self, x: Tensor) -> Tensor:
        x = zscore_per_image(x.to(self.weight.dtype), _EPS)
        maps = F.conv2d(x, self.weight).flatten(2)  # (N, K, positions)
        maps = (maps - maps.mean(2, keepdim=True)) / maps.std(2, keepdim=True).clamp_min(_EPS)
        weights = torch.softmax(torch.cat([maps, -maps], dim=1) / self.temperature, dim=2)
        return (weights @ self.grid).flatten(1)  # (N, 2K * 2): x, y of each map

    def extra_repr(self) -> str:
        return (f"in_shape={self.in_shape}, num_maps={self.num_maps}, filter_size={self.filter_size}, "
                f"temperature={self.temperature}")


class KeypointELM(FeatureModule):
    """KP-ELM: :class:`SpatialSoftArgmax` keypoints, standardised, then a random cosine layer.

    The keypoints' mean and standard deviation are fitted by ``fit_`` (no gradients); the hidden
    layer is a :class:`RandomFeatures` with ``activation="cos"`` (random Fourier features of a
    Gaussian kernel on the standardised keypoints). Every weight is random or a statistic of the
    fit data: an ELM. Made for tasks whose value depends on where things are relative to each
    other (an arm's hand and its target), which pooled random features of pixels represent poorly.

    Args:
        in_shape: ``(C, H, W)`` of the input images.
        num_maps: random filters of the keypoint layer (``4 * num_maps`` keypoint coordinates).
        filter_size: their side (1: colour directions).
        temperature: the soft-argmax temperature (see :class:`SpatialSoftArgmax`).
        num_features: cosine units ``L``.
        input_scale: scale of the cosine layer's projection (kernel bandwidth
            ``sqrt(4 * num_maps) / input_scale`` in standardised keypoint units).
        seed: seed of the filters (the cosine layer draws from ``seed + 1``).
        in_key: input key.
        out_key: output key.

    Examples:
        >>> import torch
        >>> from torchrl_elm.modules.keypoints import KeypointELM
        >>> enc = KeypointELM(in_shape=(3, 16, 16), num_maps=4, num_features=32)
        >>> enc = enc.fit_(torch.rand(20, 3, 16, 16))
        >>> enc.encode(torch.rand(5, 3, 16, 16)).shape
        torch.Size([5, 32])
    """

    def __init__(
        self,
        *,
        in_shape: Sequence[int],
        num_maps: int = 16,
        filter_size: int = 1,
        temperature: float = 1.0,
        num_features: int = 2048,
        input_scale: float = 1.0,
        seed: int = 0,
        in_key: NestedKey = "observation",
        out_key: NestedKey = "hidden",
    ) -> None:
        super().__init__(in_shape=in_shape, in_key=in_key, out_key=out_key, image=True)
        self.keypoints = SpatialSoftArgmax(in_shape=in_shape, num_maps=num_maps, filter_size=filter_size,
                                           temperature=temperature, seed=seed)
        self.cosine = Standardized(RandomFeatures(in_shape=self.keypoints.out_features, num_features=num_features,
                                                  activation="cos", input_scale=input_scale, seed=seed + 1))

    @property
    def out_features(self) -> int:
        """Number of cosine units."""
        return self.cosine.out_features

    @property
    def fitted(self) -> bool:
        """Whether the keypoint statistics have been fitted."""
        return bool(self.cosine.fitted)

    def _encode_flat(self, x: Tensor) -> Tensor:
        if not self.fitted:
            raise RuntimeError(f"{type(self).__name__} is not fitted: call fit_(data) first")
        return self.cosine._encode_flat(self.keypoints._encode_flat(x))

    @torch.no_grad()
    def fit_(self, data: Tensor | TensorDictBase | Iterable[Tensor | TensorDictBase]) -> KeypointELM:
        """Fits the keypoints' mean and standard deviation on ``data`` (one batch or an iterable).

        Raises:
            ValueError: on a wrong trailing shape, NaN/inf values or fewer than 2 samples.
        """
        like = self.keypoints.weight
        self.cosine.fit_([self.keypoints._encode_rows(flat_fit_batch(self, b, like=like)) for b in iter_batches(data)])
        return self
