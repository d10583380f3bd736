"""Pre-trains the CH-ELM conv trunk on sklearn's handwritten digits (no download, no RL labels).

    python recipes/pretrain_trunk.py                      # -> results/trunks/digits_c16-32_32px.pt
    python recipes/pretrain_trunk.py --channels 1 --out results/trunks/digits_c16-32_32px_gray.pt

The thesis's CH-ELM puts a *pre-trained* CNN in front of H-ELM. With no network here, the trunk
is trained on a labelled image set that is unrelated to the RL tasks' optimal actions (so the
solution does not leak): sklearn's 8×8 digits (1,797 images, 10 classes), upscaled bilinearly to
the recipes' ``image_size`` (32), replicated to 3 channels (RGB observations) and given random
colour tints, inverted polarity and ±3 pixel shifts so that the filters see colour edges and
translations; ``--channels 1`` trains a trunk for grayscale observations (random grey levels for
the digit and its background instead of colours). The architecture is the pipeline's CH-ELM
default (``torchrl_elm.models.CHELM_TRUNK_DEFAULTS``: conv 16@5×5/2, ReLU, conv 32@3×3/2, ReLU). Writes the trunk with
``ConvTrunk.save`` and ``<file>.json`` with the wall time, which ``run_recipes.py`` adds to every
CH-ELM run's time to threshold (BENCHMARKS.md: pre-training counts).
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import torch
import torch.nn.functional as F

DEFAULT_OUT = "results/trunks/digits_c16-32_32px.pt"


def digits_images(image_size: int = 32, copies: int = 3, seed: int = 0,
                  channels: int = 3) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor, torch.Tensor]:
    """Augmented digits with ``channels`` channels (3: random colours, 1: random grey levels):
    (train_x, train_y, test_x, test_y), images float in [0, 1]."""
    from sklearn.datasets import load_digits

    data = load_digits()
    x = torch.tensor(data.images, dtype=torch.float32).unsqueeze(1) / 16.0
    y = torch.tensor(data.target, dtype=torch.long)
    gen = torch.Generator().manual_seed(seed)
    perm = torch.randperm(len(y), generator=gen)
    n_test = len(y) // 5
    test, train = perm[:n_test], perm[n_test:]
    x = F.interpolate(x, size=(image_size - 8, image_size - 8), mode="bilinear", align_corners=False)

    def augment(xs: torch.Tensor, reps: int) -> torch.Tensor:
        out = []
        for _ in range(reps):
            n = xs.shape[0]
            canvas = torch.zeros(n, 1, image_size, image_size)
            dx = torch.randint(0, 9, (n,), generator=gen)
            dy = torch.randint(0, 9, (n,), generator=gen)
            for i in range(n):
                canvas[i, :, dy[i]:dy[i] + image_size - 8, dx[i]:dx[i] + image_size - 8] = xs[i]
            fg = torch.rand(n, channels, 1, 1, generator=gen)
            bg = torch.rand(n, channels, 1, 1, generator=gen)
            out.append(bg + (fg - bg) * canvas)
        return torch.cat(out).clamp(0, 1)

    xtr = augment(x[train], copies)
    ytr = y[train].repeat(copies)
    xte = augment(x[test], 1)
    return xtr, ytr, xte, y[test]


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--out", default=DEFAULT_OUT)
    parser.add_argument("--image-size", type=int, default=32)
    parser.add_argument("--epochs", type=int, default=8)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--channels", type=int, choices=(1, 3), default=3,
                        help="image channels of the observations the trunk will see (3: RGB, 1: grayscale)")
    args = parser.parse_args(argv)
    torch.set_num_threads(1)
    from torchrl_elm.models import CHELM_TRUNK_DEFAULTS
    from torchrl_elm.modules.conv_trunk import pretrain_conv_trunk

    tic = time.perf_counter()
    xtr, ytr, xte, yte = digits_images(args.image_size, seed=args.seed, channels=args.channels)
    trunk_kwargs = dict(CHELM_TRUNK_DEFAULTS)
    trunk = pretrain_conv_trunk(xtr, ytr, trunk_kwargs=trunk_kwargs, epochs=args.epochs, seed=args.seed)
    seconds = time.perf_counter() - tic
    # Held-out check of the trunk: a ridge read-out of its flattened features (closed form).
    with torch.no_grad():
        ftr, fte = trunk(xtr).flatten(1).double(), trunk(xte).flatten(1).double()
    ftr1 = torch.cat([ftr, torch.ones(len(ftr), 1, dtype=ftr.dtype)], 1)
    fte1 = torch.cat([fte, torch.ones(len(fte), 1, dtype=fte.dtype)], 1)
    targets = F.one_hot(ytr, 10).double()
    gram = ftr1.T @ ftr1 / len(ftr1)
    beta = torch.linalg.solve(gram + 1e-3 * gram.diagonal().mean() * torch.eye(len(gram), dtype=gram.dtype),
                              ftr1.T @ targets / len(ftr1))
    acc = float(((fte1 @ beta).argmax(1) == yte).double().mean())
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    trunk.save(out)
    meta = {"seconds": seconds, "dataset": "sklearn digits, augmented", "train_images": len(ytr),
            "test_accuracy_ridge_readout": acc, "trunk_kwargs": trunk_kwargs, "epochs": args.epochs,
            "image_size": args.image_size, "seed": args.seed, "channels": args.channels}
    out.with_suffix(out.suffix + ".json").write_text(json.dumps(meta, indent=2))
    print(f"pretrained trunk -> {out} in {seconds:.1f} s; held-out digits accuracy (ridge read-out) {acc:.3f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
