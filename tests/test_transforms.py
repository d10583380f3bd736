"""Tests for :mod:`torchrl_elm.transforms` (the torchvision-free ``Resize``)."""

from __future__ import annotations

import subprocess
import sys
import textwrap

import cv2
import gymnasium as gym
import numpy as np
import pytest
import torch
from tensordict import TensorDict
from torchrl.data import Bounded, Composite, Unbounded
from torchrl.envs import (
    CatFrames,
    Compose,
    GrayScale,
    GymEnv,
    GymWrapper,
    ToTensorImage,
    TransformedEnv,
)
from torchrl.envs.utils import check_env_specs

from torchrl_elm.transforms import INTERPOLATION_MODES, Resize

DEVICES = ["cpu"] + (["cuda"] if torch.cuda.is_available() else [])
TOY_ID = "TorchrlElmToyPixels-v0"
TOY_H, TOY_W = 48, 64  # non-square on purpose, to catch H/W mix-ups


class ToyPixelEnv(gym.Env):
    """Tiny env whose observation (and ``rgb_array`` render) is an RGB uint8 frame.

    Stands in for ``CartPole-v1`` with ``from_pixels=True``, whose renderer needs pygame. The
    frame is a bar whose width grows with the step count, so successive frames differ.
    """

    metadata = {"render_modes": ["rgb_array"], "render_fps": 30}

    def __init__(self, render_mode: str | None = "rgb_array", episode_len: int = 5) -> None:
        self.render_mode = render_mode
        self.episode_len = episode_len
        self.observation_space = gym.spaces.Box(0, 255, (TOY_H, TOY_W, 3), np.uint8)
        self.action_space = gym.spaces.Discrete(2)
        self._t = 0

    def _frame(self) -> np.ndarray:
        frame = np.full((TOY_H, TOY_W, 3), 30, np.uint8)
        frame[:, : 7 * (self._t + 1) % TOY_W, 0] = 220
        return frame

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        self._t = 0
        return self._frame(), {}

    def step(self, action):
        self._t += 1
        return self._frame(), 1.0, self._t >= self.episode_len, False, {}

    def render(self) -> np.ndarray:
        return self._frame()


if TOY_ID not in gym.registry:
    gym.register(TOY_ID, entry_point=ToyPixelEnv)


def _checkerboard(size: int, cell: int) -> np.ndarray:
    i = np.arange(size)
    return (((i[:, None] // cell) + (i[None, :] // cell)) % 2).astype(np.float32)


def _pixels(x: torch.Tensor) -> TensorDict:
    return TensorDict({"pixels": x}, batch_size=x.shape[:-3])


# --------------------------------------------------------------------------- shapes and dtypes


@pytest.mark.parametrize("device", DEVICES)
@pytest.mark.parametrize("lead", [(), (4,), (2, 3)])
@pytest.mark.parametrize("interpolation", INTERPOLATION_MODES)
def test_shapes_any_leading_dims(device, lead, interpolation):
    x = torch.rand(*lead, 3, 40, 56, device=device)
    out = Resize(20, 28, interpolation=interpolation)(_pixels(x))["pixels"]
    assert out.shape == (*lead, 3, 20, 28)
    assert out.device == x.device
    assert out.dtype == x.dtype


def test_size_order_matches_torchrl():
    # TorchRL's Resize(w, h) yields (..., w, h): w is the number of rows.
    out = Resize(64, 84)(_pixels(torch.rand(3, 210, 160)))["pixels"]
    assert out.shape == (3, 64, 84)
    assert Resize((64, 84)).size == (64, 84)
    assert Resize(16).size == (16, 16)


def test_non_contiguous_input():
    # ToTensorImage permutes HWC -> CHW, so its output is a non-contiguous view.
    x = torch.rand(2, 40, 56, 3).permute(0, 3, 1, 2)
    out = Resize(20, 28)(_pixels(x))["pixels"]
    torch.testing.assert_close(out, Resize(20, 28)(_pixels(x.contiguous()))["pixels"])


def test_same_size_is_identity():
    x = torch.rand(3, 16, 16)
    assert Resize(16)(_pixels(x))["pixels"] is x


@pytest.mark.parametrize("device", DEVICES)
@pytest.mark.parametrize("interpolation", INTERPOLATION_MODES)
def test_uint8_dtype_preserved(device, interpolation):
    x = torch.randint(0, 256, (2, 3, 40, 56), dtype=torch.uint8, device=device)
    out = Resize(17, 29, interpolation=interpolation)(_pixels(x))["pixels"]
    assert out.dtype == torch.uint8
    assert out.shape == (2, 3, 17, 29)
    # Rounded, not truncated: matches the float computation to within half a grey level.
    ref = Resize(17, 29, interpolation=interpolation)(_pixels(x.float()))["pixels"]
    assert (out.float() - ref.clamp(0, 255)).abs().max() <= 0.5 + 1e-4


def test_half_precision_kept():
    x = torch.rand(3, 32, 32, dtype=torch.bfloat16)
    out = Resize(16)(_pixels(x))["pixels"]
    assert out.dtype == torch.bfloat16
    assert out.shape == (3, 16, 16)


# --------------------------------------------------------------------------------------- values


@pytest.mark.parametrize("interpolation", INTERPOLATION_MODES)
@pytest.mark.parametrize("size", [(19, 27), (100, 130)])  # down- and upscale
def test_constant_image_stays_constant(interpolation, size):
    x = torch.full((2, 3, 48, 64), 0.7)
    out = Resize(*size, interpolation=interpolation)(_pixels(x))["pixels"]
    torch.testing.assert_close(out, torch.full_like(out, 0.7), atol=1e-6, rtol=0)
    x8 = torch.full((3, 48, 64), 201, dtype=torch.uint8)
    out8 = Resize(*size, interpolation=interpolation)(_pixels(x8))["pixels"]
    assert bool((out8 == 201).all())


@pytest.mark.parametrize("cell", [1, 2, 8])
@pytest.mark.parametrize("factor", [2, 4])
def test_area_matches_cv2_inter_area(cell, factor):
    board = _checkerboard(64, cell)
    size = 64 // factor
    ref = cv2.resize(board, (size, size), interpolation=cv2.INTER_AREA)
    out = Resize(size, interpolation="area")(_pixels(torch.from_numpy(board)[None]))["pixels"]
    np.testing.assert_allclose(out[0].numpy(), ref, atol=1e-5, rtol=0)


@pytest.mark.parametrize("interpolation", ["bilinear", "bicubic"])
def test_antialiased_downscale_of_fine_checkerboard(interpolation):
    # A 1-pixel checkerboard sits at the Nyquist frequency: box-averaging (INTER_AREA) gives a
    # flat 0.5. The antialiased triangle/cubic filters get within ~3e-3 (measured 2.6e-3 and
    # 3.0e-3, the error being at the borders); a plain point-sampling resize would not.
    board = _checkerboard(64, 1)
    ref = cv2.resize(board, (16, 16), interpolation=cv2.INTER_AREA)
    x = torch.from_numpy(board)[None]
    out = Resize(16, interpolation=interpolation)(_pixels(x))["pixels"]
    np.testing.assert_allclose(out[0].numpy(), ref, atol=5e-3, rtol=0)


def test_antialias_prevents_aliasing_at_odd_factor():
    # At factor 3 point sampling hits pixel centres and returns the 0/1 pattern itself.
    x = torch.from_numpy(_checkerboard(60, 1))[None]
    nearest = Resize(20, interpolation="nearest")(_pixels(x))["pixels"]
    bilinear = Resize(20, interpolation="bilinear")(_pixels(x))["pixels"]
    assert (nearest - 0.5).abs().min() == pytest.approx(0.5)
    assert (bilinear - 0.5).abs().max() < 1e-2


@pytest.mark.skipif(not torch.cuda.is_available(), reason="needs CUDA")
@pytest.mark.parametrize("interpolation", INTERPOLATION_MODES)
def test_cuda_matches_cpu(interpolation):
    x = torch.rand(2, 3, 48, 64)
    t = Resize(20, 28, interpolation=interpolation)
    cpu = t(_pixels(x))["pixels"]
    gpu = t(_pixels(x.cuda()))["pixels"]
    torch.testing.assert_close(gpu.cpu(), cpu, atol=1e-5, rtol=0)


# ----------------------------------------------------------------------------------------- spec


def test_spec_shape_updated_bounds_kept():
    spec = Composite(
        pixels=Bounded(low=0, high=255, shape=(4, 3, 48, 64), dtype=torch.uint8),
        other=Unbounded(shape=(4, 2)),
        shape=(4,),
    )
    out = Resize(24, 32).transform_observation_spec(spec.clone())
    pixels = out["pixels"]
    assert pixels.shape == (4, 3, 24, 32)
    assert pixels.dtype == torch.uint8
    assert bool((pixels.space.low == 0).all()) and bool((pixels.space.high == 255).all())
    assert pixels.space.low.shape == (4, 3, 24, 32)
    assert out["other"] == spec["other"]


def test_spec_out_key_and_non_constant_bounds():
    low = torch.zeros(3, 8, 8)
    high = torch.ones(3, 8, 8)
    high[:, :, 4:] = 2.0
    spec = Composite(pixels=Bounded(low=low, high=high, shape=(3, 8, 8)))
    t = Resize(4, interpolation="area", in_keys=["pixels"], out_keys=[("small", "pixels")])
    out = t.transform_observation_spec(spec.clone())
    assert out["pixels"].shape == (3, 8, 8)
    small = out["small", "pixels"]
    assert small.shape == (3, 4, 4)
    torch.testing.assert_close(small.space.high[:, :, :2], torch.ones(3, 4, 2))
    torch.testing.assert_close(small.space.high[:, :, 2:], torch.full((3, 4, 2), 2.0))


def test_spec_unbounded_leaf():
    out = Resize(10, 12).transform_observation_spec(Unbounded(shape=(2, 1, 30, 40)))
    assert out.shape == (2, 1, 10, 12)


# ------------------------------------------------------------------------------------------ envs


@pytest.mark.parametrize(
    "to_tensor",
    [
        pytest.param(lambda: ToTensorImage(), id="float"),
        pytest.param(lambda: ToTensorImage(from_int=False, dtype=torch.uint8), id="uint8"),
    ],
)
def test_env_from_pixels_check_env_specs(to_tensor):
    # Same pipeline as GymEnv("CartPole-v1", from_pixels=True, pixels_only=True), whose
    # renderer needs pygame (not installed): a registered toy env with rgb_array rendering.
    env = TransformedEnv(
        GymEnv(TOY_ID, from_pixels=True, pixels_only=True), Compose(to_tensor(), Resize(32, 32))
    )
    check_env_specs(env, seed=0)
    assert env.observation_spec["pixels"].shape == (3, 32, 32)
    first = env.reset()["pixels"]  # the first frame of the episode is resized too (_reset)
    assert first.shape == (3, 32, 32)
    rollout = env.rollout(8, break_when_any_done=False)
    assert rollout["pixels"].shape == (8, 3, 32, 32)
    assert rollout["next", "pixels"].shape == (8, 3, 32, 32)
    assert rollout["pixels"].dtype == env.observation_spec["pixels"].dtype
    torch.testing.assert_close(rollout["pixels"][0], first)


def test_env_with_grayscale_and_catframes():
    env = TransformedEnv(
        GymWrapper(ToyPixelEnv()),
        Compose(
            ToTensorImage(),
            GrayScale(),
            Resize(24, 40),
            CatFrames(N=2, dim=-3, in_keys=["pixels"]),
        ),
    )
    check_env_specs(env, seed=0)
    assert env.observation_spec["pixels"].shape == (2, 24, 40)
    rollout = env.rollout(12, break_when_any_done=False)
    assert rollout["pixels"].shape == (12, 2, 24, 40)
    # Replay-style batch of stacked frames goes through Resize too.
    again = Resize(12, 20)(rollout.select("pixels"))["pixels"]
    assert again.shape == (12, 2, 12, 20)


# ---------------------------------------------------------------------------------------- errors


@pytest.mark.parametrize("w, h", [(0, None), (-3, None), (32, 0), (32, -1)])
def test_non_positive_size_raises(w, h):
    with pytest.raises(ValueError, match=r"positive int, got -?\d"):
        Resize(w, h)


@pytest.mark.parametrize("w", [32.5, "32", True])
def test_non_integer_size_raises(w):
    with pytest.raises(TypeError, match="positive int"):
        Resize(w)


def test_bad_size_pair_raises():
    with pytest.raises(ValueError, match="pair"):
        Resize((1, 2, 3))


@pytest.mark.parametrize("interpolation", ["lanczos", "BILINEAR", "box", None])
def test_unknown_interpolation_raises(interpolation):
    with pytest.raises(ValueError, match="unknown interpolation") as info:
        Resize(32, interpolation=interpolation)
    assert repr(interpolation) in str(info.value)
    assert "'bilinear'" in str(info.value) and "'area'" in str(info.value)


@pytest.mark.parametrize("shape", [(32,), (32, 32)])
def test_too_few_dims_raises(shape):
    with pytest.raises(ValueError, match=r"at least 3 dims, got shape \(32"):
        Resize(16)(TensorDict({"pixels": torch.rand(shape)}))


def test_too_few_dims_spec_raises():
    with pytest.raises(ValueError, match=r"got shape \(32, 32\)"):
        Resize(16).transform_observation_spec(Unbounded(shape=(32, 32)))


# ------------------------------------------------------------------------------------ no torchvision


def test_does_not_import_torchvision():
    # torchvision is not installed here, so also record *attempted* imports while resizing: a
    # helper trying torchvision inside ``try/except ImportError`` would still be caught. (Importing
    # torchrl itself probes ``importlib.util.find_spec("torchvision")``; that imports nothing.)
    code = textwrap.dedent(
        """
        import sys

        attempted = []

        class Recorder:
            def find_spec(self, name, path=None, target=None):
                if name.split(".")[0] == "torchvision":
                    attempted.append(name)
                return None

        import torch
        from tensordict import TensorDict
        from torchrl_elm.transforms import INTERPOLATION_MODES, Resize

        sys.meta_path.insert(0, Recorder())
        for mode in INTERPOLATION_MODES:
            for x in (torch.rand(3, 16, 16), torch.randint(0, 256, (2, 3, 16, 16), dtype=torch.uint8)):
                Resize(8, interpolation=mode)(TensorDict({"pixels": x}, x.shape[:-3]))
        assert "torchvision" not in sys.modules, "torchvision imported"
        assert not attempted, f"torchvision import attempted: {attempted}"
        """
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
