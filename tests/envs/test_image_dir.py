"""Loading real photo datasets (class-per-subfolder) into the visual tasks."""

from __future__ import annotations

import cv2
import numpy as np
import pytest

from envs.image_folder import load_image_folder
from tests.envs.helpers import make, write_image_folder


def _matches_class(obs: np.ndarray, images: np.ndarray) -> bool:
    bar = max(2, obs.shape[0] // 32)
    return any(np.array_equal(obs[:-bar], image[:-bar]) for image in images)


def test_rps_image_dir(rps_dir):
    env = make("torchrl_elm/RockPaperScissors-v0", image_dir=str(rps_dir), image_size=32)
    _, images = load_image_folder(rps_dir, 32, ("rock", "paper", "scissors"))
    obs, _ = env.reset(seed=0)
    for _ in range(12):
        assert obs.shape == (32, 32, 3)
        shown = env.unwrapped.get_state().shown
        assert _matches_class(obs, images[shown])
        obs, reward, terminated, _, _ = env.step((shown + 1) % 3)
        assert reward == 1.0
        if terminated:
            obs, _ = env.reset()


def test_sorting_image_dir(objects_dir):
    env = make("torchrl_elm/ObjectSorting-v0", image_dir=objects_dir)
    names, images = load_image_folder(objects_dir, 64)
    assert names == ("apple", "bolt", "cup", "duck") and env.action_space.n == 4
    assert env.unwrapped.class_names == names
    obs, _ = env.reset(seed=0)
    for _ in range(5):
        label = env.unwrapped.optimal_actions()[0]
        assert _matches_class(obs, images[label])
        obs, reward, *_ = env.step(label)
        assert reward == 1.0


def test_sorting_image_dir_n_classes_mismatch(objects_dir):
    with pytest.raises(ValueError, match="4 class folders"):
        make("torchrl_elm/ObjectSorting-v0", image_dir=objects_dir, n_classes=3)


def test_missing_dir(tmp_path):
    missing = tmp_path / "nope"
    with pytest.raises(ValueError, match="nope.*not a directory"):
        make("torchrl_elm/RockPaperScissors-v0", image_dir=str(missing))
    with pytest.raises(ValueError, match="not a directory"):
        make("torchrl_elm/ObjectSorting-v0", image_dir=str(missing))


def test_missing_class_folder(tmp_path):
    root = write_image_folder(tmp_path / "rps", ("rock", "paper"))
    with pytest.raises(ValueError, match=r"lacks the class folder\(s\) \['scissors'\]"):
        make("torchrl_elm/RockPaperScissors-v0", image_dir=str(root))
    one = write_image_folder(tmp_path / "one", ("only",))
    with pytest.raises(ValueError, match="at least 2"):
        make("torchrl_elm/ObjectSorting-v0", image_dir=str(one))


def test_empty_class_folder(tmp_path):
    root = write_image_folder(tmp_path / "rps", ("rock", "paper"))
    (root / "scissors").mkdir()
    (root / "scissors" / "readme.txt").write_text("no images here")
    with pytest.raises(ValueError, match="scissors.*holds no image"):
        make("torchrl_elm/RockPaperScissors-v0", image_dir=str(root))


def test_unreadable_image(tmp_path):
    root = write_image_folder(tmp_path / "rps", ("rock", "paper", "scissors"))
    (root / "paper" / "broken.png").write_bytes(b"definitely not a png")
    with pytest.raises(ValueError, match="broken.png"):
        make("torchrl_elm/RockPaperScissors-v0", image_dir=str(root))


def test_images_are_resized_rgb(tmp_path):
    root = tmp_path / "rgb"
    for name in ("a", "b"):
        (root / name).mkdir(parents=True)
        bgr = np.zeros((10, 20, 3), np.uint8)
        bgr[..., 2] = 255  # pure red in BGR order
        cv2.imwrite(str(root / name / "x.jpg"), bgr)
    _, images = load_image_folder(root, 16)
    assert images[0].shape == (1, 16, 16, 3)
    assert images[0][0, 8, 8, 0] > 200 and images[0][0, 8, 8, 2] < 50  # RGB order
