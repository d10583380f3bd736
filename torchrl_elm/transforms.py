"""Image transforms for TorchRL envs that do not need torchvision.

TorchRL's own :class:`torchrl.envs.transforms.Resize` (like ``Crop`` and ``CenterCrop``) imports
torchvision, which cannot be installed beside the CPU build of torch this project pins. The
:class:`Resize` here is a drop-in replacement built on :func:`torch.nn.functional.interpolate`;
:class:`GaussianBlur` low-pass filters frames (TorchRL has none; torchvision's needs torchvision);
:class:`MedianColorDistance` maps a frame to how far each pixel's colour is from the frame's
median colour (one channel), so an object brighter or darker than its background looks the same.
"""

from __future__ import annotations

import math
import operator
from collections.abc import Sequence
from copy import copy
from typing import Literal

import torch
import torch.nn.functional as F
from tensordict import TensorDictBase
from tensordict.utils import NestedKey
from torchrl.data import Composite, TensorSpec
from torchrl.data.tensor_specs import ContinuousBox
from torchrl.envs.transforms import ObservationTransform

__all__ = ["INTERPOLATION_MODES", "GaussianBlur", "MedianColorDistance", "Resize"]

InterpolationMode = Literal["nearest", "nearest-exact", "bilinear", "bicubic", "area"]

#: Interpolation names accepted by :class:`Resize`, as understood by ``F.interpolate``.
INTERPOLATION_MODES: tuple[str, ...] = ("nearest", "nearest-exact", "bilinear", "bicubic", "area")

# Modes for which F.interpolate takes ``antialias`` (and ``align_corners``).
_ANTIALIAS_MODES = ("bilinear", "bicubic")


def _positive_size(value: object, name: str) -> int:
    if isinstance(value, bool):
        raise TypeError(f"Resize: {name} must be a positive int, got {value!r}.")
    try:
        size = operator.index(value)
    except TypeError:
        raise TypeError(
            f"Resize: {name} must be a positive int, got {value!r} ({type(value).__name__})."
        ) from None
    if size <= 0:
        raise ValueError(f"Resize: {name} must be a positive int, got {size}.")
    return size


class _FrameTransform(ObservationTransform):
    """An observation transform of ``(..., C, H, W)`` frames, the first frame of every episode too.

    ``in_keys`` default to ``["pixels"]`` and ``out_keys`` to ``in_keys``. A subclass whose output
    spec differs from its input's defines :meth:`_transform_leaf_spec` for one image spec.
    """

    def __init__(
        self,
        in_keys: Sequence[NestedKey] | None = None,
        out_keys: Sequence[NestedKey] | None = None,
    ) -> None:
        if in_keys is None:
            in_keys = ["pixels"]
        if out_keys is None:
            out_keys = copy(in_keys)
        super().__init__(in_keys=in_keys, out_keys=out_keys)

    def _require_spec_frames(self, spec: TensorSpec) -> None:
        if len(spec.shape) < 3:
            raise ValueError(
                f"{type(self).__name__} expects an image spec of shape (..., C, H, W) with at least 3 dims, "
                f"got shape {tuple(spec.shape)}."
            )

    def _transform_leaf_spec(self, spec: TensorSpec) -> TensorSpec:
        return spec

    def transform_observation_spec(self, observation_spec: TensorSpec) -> TensorSpec:
        """Every ``out_key`` entry holds its ``in_key`` image spec as this transform changes it.

        Args:
            observation_spec (TensorSpec): the env's observation spec, usually a ``Composite``.

        Returns:
            The spec, with every ``out_key`` entry holding the transformed image spec.
        """
        if not isinstance(observation_spec, Composite):
            return self._transform_leaf_spec(observation_spec)
        keys = observation_spec.keys(True, True)
        for in_key, out_key in zip(self.in_keys, self.out_keys, strict=True):
            if in_key in keys:
                observation_spec[out_key] = self._transform_leaf_spec(observation_spec[in_key].clone())
        return observation_spec

    def _require_frames(self, observation: torch.Tensor) -> None:
        if observation.ndim < 3:
            raise ValueError(
                f"{type(self).__name__} expects images of shape (..., C, H, W) with at least 3 dims, got shape "
                f"{tuple(observation.shape)}."
            )

    def _map_frames(self, observation: torch.Tensor, fn, verb: str) -> torch.Tensor:
        """``fn`` on the frames as one ``(N, C, H, W)`` float batch, back in the input's dtype and leading dims.

        Floating frames are computed in their dtype (float16/bfloat16 in float32); integer
        frames in floating point, then rounded and clamped back into the dtype.
        """
        dtype = observation.dtype
        if dtype == torch.bool or dtype.is_complex:
            raise TypeError(f"{type(self).__name__}: cannot {verb} a {dtype} image.")
        lead, chw = observation.shape[:-3], observation.shape[-3:]
        x = observation.reshape(math.prod(lead), *chw)
        if dtype.is_floating_point:
            y = fn(x.to(dtype if dtype in (torch.float32, torch.float64) else torch.float32))
        else:
            info = torch.iinfo(dtype)
            y = fn(x.to(torch.float64 if info.bits > 16 else torch.float32)).round_().clamp_(info.min, info.max)
        return y.to(dtype).reshape(*lead, *y.shape[1:])

    def _reset(
        self, tensordict: TensorDictBase, tensordict_reset: TensorDictBase
    ) -> TensorDictBase:
        # Without this the first observation of each episode would come out untransformed.
        previous = self.missing_tolerance
        self.set_missing_tolerance(True)
        try:
            return self._call(tensordict_reset)
        finally:
            self.set_missing_tolerance(previous)


class Resize(_FrameTransform):
    """Resizes pixel observations of shape ``(..., C, H, W)`` without torchvision.

    Same constructor and output shapes as TorchRL's :class:`~torchrl.envs.transforms.Resize`,
    implemented with :func:`torch.nn.functional.interpolate`, so it runs on CPU and CUDA
    tensors and never imports torchvision.

    * **Output size.** The resized image has spatial shape ``(w, h)``, exactly as TorchRL's
      ``Resize`` (which hands ``[w, h]`` to torchvision, whose ``size`` is ``(rows, columns)``):
      ``Resize(64, 84)`` turns ``(3, 210, 160)`` into ``(3, 64, 84)``. Despite its name,
      ``w`` is therefore the number of rows. Square sizes are unaffected.
    * **Leading dims.** Any number: an unbatched ``(C, H, W)`` frame from a single env, a
      ``(B, C, H, W)`` replay batch, ``(B, T, C, H, W)``, frames stacked by ``CatFrames`` …
    * **Antialiasing.** ``"bilinear"`` and ``"bicubic"`` use ``antialias=True`` as torchvision
      does, so downscaling low-pass filters instead of aliasing (upscaling is unchanged for
      bilinear; bicubic uses the PIL kernel ``a=-0.5``, as torchvision). ``"area"`` averages
      pixel blocks and equals OpenCV's ``INTER_AREA`` for integer downscale factors.
    * **Dtypes.** Floating inputs keep their dtype (float16/bfloat16 are computed in float32).
      Integer inputs (e.g. ``uint8`` frames) are resized in floating point, rounded, clamped to
      the dtype's range and cast back, so the dtype is kept.
    * **Spec.** :meth:`transform_observation_spec` updates the shape and keeps the bounds:
      constant bounds (the usual ``[0, 255]`` or ``[0, 1]``) are kept exactly; non-constant
      bounds are resized with the same interpolation. ``"bicubic"`` can overshoot the range of
      a float image (as in torchvision), so with a bounded float spec prefer another mode.

    Args:
        w (int or pair of ints): number of output rows (see above). A ``(w, h)`` pair is also
            accepted, as in TorchRL.
        h (int, optional): number of output columns. Defaults to ``w``.
        interpolation (str, optional): one of ``"nearest"``, ``"nearest-exact"``,
            ``"bilinear"``, ``"bicubic"``, ``"area"``. Defaults to ``"bilinear"``.
        in_keys (sequence of NestedKey, optional): entries to resize. Defaults to
            ``["pixels"]``.
        out_keys (sequence of NestedKey, optional): entries to write. Defaults to ``in_keys``.

    Raises:
        ValueError: if a size is not positive or ``interpolation`` is unknown; at call time,
            if an image has fewer than 3 dims.
        TypeError: if a size is not an integer.

    Examples:
        >>> import torch
        >>> from tensordict import TensorDict
        >>> from torchrl_elm.transforms import Resize
        >>> t = Resize(32, 48)
        >>> td = TensorDict({"pixels": torch.randint(0, 256, (4, 3, 64, 96), dtype=torch.uint8)}, [4])
        >>> out = t(td)["pixels"]
        >>> out.shape, out.dtype
        (torch.Size([4, 3, 32, 48]), torch.uint8)
        >>> Resize(16)(TensorDict({"pixels": torch.rand(3, 64, 64)}))["pixels"].shape
        torch.Size([3, 16, 16])

        In an env, after ``ToTensorImage`` (the first frame of each episode is resized too):

        >>> from torchrl.envs import Compose, GymEnv, ToTensorImage, TransformedEnv
        >>> env = TransformedEnv(  # doctest: +SKIP
        ...     GymEnv("CartPole-v1", from_pixels=True, pixels_only=True),
        ...     Compose(ToTensorImage(), Resize(84, 84)),
        ... )
    """

    def __init__(
        self,
        w: int | Sequence[int],
        h: int | None = None,
        interpolation: InterpolationMode = "bilinear",
        in_keys: Sequence[NestedKey] | None = None,
        out_keys: Sequence[NestedKey] | None = None,
    ) -> None:
        if isinstance(w, (list, tuple)):
            if len(w) != 2 or h is not None:
                raise ValueError(
                    f"Resize: w given as a sequence must be a (w, h) pair with h=None, "
                    f"got w={w!r}, h={h!r}."
                )
            w, h = w
        w = _positive_size(w, "w")
        h = w if h is None else _positive_size(h, "h")
        if not isinstance(interpolation, str) or interpolation not in INTERPOLATION_MODES:
            raise ValueError(
                f"Resize: unknown interpolation {interpolation!r}; expected one of "
                f"{INTERPOLATION_MODES}."
            )
        super().__init__(in_keys=in_keys, out_keys=out_keys)
        self.w = w
        self.h = h
        self.interpolation = interpolation

    @property
    def size(self) -> tuple[int, int]:
        """The output spatial shape ``(w, h)``, i.e. ``(rows, columns)``."""
        return (self.w, self.h)

    def _interpolate(self, x: torch.Tensor) -> torch.Tensor:
        if self.interpolation in _ANTIALIAS_MODES:
            return F.interpolate(
                x, size=self.size, mode=self.interpolation, align_corners=False, antialias=True
            )
        return F.interpolate(x, size=self.size, mode=self.interpolation)

    def _apply_transform(self, observation: torch.Tensor) -> torch.Tensor:
        self._require_frames(observation)
        if observation.shape[-2:] == torch.Size(self.size):
            return observation
        return self._map_frames(observation, self._interpolate, "interpolate")

    def _resize_bound(self, bound: torch.Tensor, shape: torch.Size) -> torch.Tensor:
        flat = bound.reshape(-1)
        if flat.numel() and bool((flat == flat[0]).all()):
            return bound.new_full(shape, flat[0].item())
        return self._apply_transform(bound)

    def _transform_leaf_spec(self, spec: TensorSpec) -> TensorSpec:
        """The image spec with shape ``(..., C, w, h)``, dtype and bounds kept."""
        self._require_spec_frames(spec)
        shape = torch.Size((*spec.shape[:-2], *self.size))
        space = spec.space
        if isinstance(space, ContinuousBox):
            space.low = self._resize_bound(space.low, shape)
            space.high = self._resize_bound(space.high, shape)
        spec.shape = shape
        return spec

    def __repr__(self) -> str:
        return (
            f"{type(self).__name__}(w={self.w}, h={self.h}, "
            f"interpolation={self.interpolation!r}, in_keys={self.in_keys}, "
            f"out_keys={self.out_keys})"
        )


def gaussian_kernel(sigma: float) -> torch.Tensor:
    """The normalised 1-D Gaussian of standard deviation ``sigma``, truncated at ``ceil(3 * sigma)``.

    Example:
        >>> gaussian_kernel(1.0).shape, round(float(gaussian_kernel(1.0).sum()), 12)
        (torch.Size([7]), 1.0)
    """
    radius = max(1, math.ceil(3 * sigma))
    t = torch.arange(-radius, radius + 1, dtype=torch.float64)
    kernel = torch.exp(-(t**2) / (2 * sigma**2))
    return kernel / kernel.sum()


class GaussianBlur(_FrameTransform):
    """Blurs pixel observations of shape ``(..., C, H, W)`` with a Gaussian of ``sigma`` pixels.

    A separable convolution per channel, the border extended by replication, so a blurred image
    keeps the input's range (every output pixel is a weighted mean of input pixels) and its spec
    is unchanged. Random-feature encoders see an object's position through the weights at the
    pixels it covers; i.i.d. weights make that a function of position as rough as white noise,
    blurred frames make it smooth, so features generalise between nearby positions (the arm:
    recipes/README.md, *Blurred frames*). Integer frames are blurred in floating point, rounded
    and cast back.

    Args:
        sigma (float): standard deviation in pixels of the image it receives (after ``Resize``).
        in_keys (sequence of NestedKey, optional): entries to blur. Defaults to ``["pixels"]``.
        out_keys (sequence of NestedKey, optional): entries to write. Defaults to ``in_keys``.

    Raises:
        ValueError: if ``sigma`` is not a positive finite number; at call time, if an image has
            fewer than 3 dims.

    Examples:
        >>> import torch
        >>> from tensordict import TensorDict
        >>> from torchrl_elm.transforms import GaussianBlur
        >>> dot = torch.zeros(1, 9, 9)
        >>> dot[0, 4, 4] = 1.0
        >>> out = GaussianBlur(1.0)(TensorDict({"pixels": dot}))["pixels"]
        >>> out.shape, round(float(out.sum()), 6), bool(out[0, 4, 4] < 1)
        (torch.Size([1, 9, 9]), 1.0, True)
    """

    def __init__(
        self,
        sigma: float,
        in_keys: Sequence[NestedKey] | None = None,
        out_keys: Sequence[NestedKey] | None = None,
    ) -> None:
        if isinstance(sigma, bool) or not isinstance(sigma, (int, float)) or not math.isfinite(sigma) or sigma <= 0:
            raise ValueError(f"GaussianBlur: sigma must be a positive finite number of pixels, got {sigma!r}.")
        super().__init__(in_keys=in_keys, out_keys=out_keys)
        self.sigma = float(sigma)
        self.register_buffer("kernel", gaussian_kernel(self.sigma), persistent=False)

    def _blur(self, x: torch.Tensor) -> torch.Tensor:
        channels, radius = x.shape[1], self.kernel.numel() // 2
        kernel = self.kernel.to(x.dtype)
        rows = kernel.view(1, 1, 1, -1).expand(channels, 1, 1, -1)
        x = F.conv2d(F.pad(x, (radius, radius, 0, 0), mode="replicate"), rows, groups=channels)
        return F.conv2d(F.pad(x, (0, 0, radius, radius), mode="replicate"), rows.transpose(-1, -2), groups=channels)

    def _apply_transform(self, observation: torch.Tensor) -> torch.Tensor:
        self._require_frames(observation)
        return self._map_frames(observation, self._blur, "blur")

    def __repr__(self) -> str:
        return f"{type(self).__name__}(sigma={self.sigma}, in_keys={self.in_keys}, out_keys={self.out_keys})"


class MedianColorDistance(_FrameTransform):
    """One channel per frame: each pixel's RMS colour distance from the frame's median colour.

    ``out[0, y, x] = sqrt(mean_c (frame[c, y, x] - median_c)^2)`` with ``median_c`` the median
    of channel ``c`` over the frame's pixels (the background's colour wherever the background
    covers more than half the frame). Random features and H-ELM's autoencoders are odd or linear
    in their input, so an object darker than the background answers them with the opposite sign
    of a brighter one of the same shape; in the distance map both are the same bright silhouette,
    and a background lit unevenly stays near 0 where it is near its median (object sorting:
    recipes/README.md, *A silhouette for the global features*). The RMS over channels keeps the
    input's range (``[0, 1]`` or ``[0, 255]``), so bounded specs keep their bounds; integer frames
    are computed in floating point, rounded and cast back.

    Args:
        in_keys (sequence of NestedKey, optional): entries to map. Defaults to ``["pixels"]``.
        out_keys (sequence of NestedKey, optional): entries to write. Defaults to ``in_keys``.

    Raises:
        ValueError: at call time, if an image has fewer than 3 dims.

    Examples:
        >>> import torch
        >>> from tensordict import TensorDict
        >>> from torchrl_elm.transforms import MedianColorDistance
        >>> frame = torch.full((3, 4, 4), 0.5)
        >>> frame[:, 1, 1] = torch.tensor([0.1, 0.5, 0.5])  # a darker red channel
        >>> frame[:, 2, 2] = torch.tensor([0.9, 0.5, 0.5])  # a brighter one
        >>> out = MedianColorDistance()(TensorDict({"pixels": frame}))["pixels"]
        >>> out.shape, round(float(out[0, 1, 1]), 4), round(float(out[0, 2, 2]), 4), float(out[0, 0, 0])
        (torch.Size([1, 4, 4]), 0.2309, 0.2309, 0.0)
    """

    @staticmethod
    def _distance(x: torch.Tensor) -> torch.Tensor:
        median = x.flatten(2).median(dim=2).values[..., None, None]
        return (x - median).pow(2).mean(dim=1, keepdim=True).sqrt()

    def _apply_transform(self, observation: torch.Tensor) -> torch.Tensor:
        self._require_frames(observation)
        return self._map_frames(observation, self._distance, "measure colour distances in")

    def _transform_leaf_spec(self, spec: TensorSpec) -> TensorSpec:
        """A one-channel image spec of the same size, bounded by ``[0, high - low]``."""
        self._require_spec_frames(spec)
        shape = torch.Size((*spec.shape[:-3], 1, *spec.shape[-2:]))
        space = spec.space
        if isinstance(space, ContinuousBox):
            # a distance is at least 0 and, as an RMS of differences within [low, high], at most high - low
            low, high = space.low.min(), space.high.max()
            space.low = space.low.new_zeros(shape)
            space.high = (high - low).expand(shape).clone()
        spec.shape = shape
        return spec

    def __repr__(self) -> str:
        return f"{type(self).__name__}(in_keys={self.in_keys}, out_keys={self.out_keys})"
