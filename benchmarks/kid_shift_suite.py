"""The domain-gap meter checked on the shift suite: KID from the demo's in-distribution set to each shift set.

Why: ``python -m simgen.card DATASET compare=PHOTOS`` reports a kernel inception distance
so that a user can tune simgen to their camera and room without labels. The meter is only
useful if it grows with the shift and sits near zero for two samples of one distribution;
this script measures exactly that on the sets ``make demo`` generated (no new data):

- two halves of the demo's training set (the null: should cover zero),
- the in-distribution set against the training set (same distribution, new seed),
- the in-distribution set against each shift set.

Usage (after ``make demo``)::

    HF_HUB_OFFLINE=1 python benchmarks/kid_shift_suite.py runs/demo [--max-images 200]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from simgen.domain_gap import MobileNetV2Features, image_paths, kid_from_features


def _rgb_paths(root: Path) -> list[Path]:
    return image_paths(root)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("demo", type=Path, help="the demo's output folder (runs/demo)")
    parser.add_argument("--max-images", type=int, default=200, help="images per set (evenly spread)")
    a = parser.parse_args()
    data = a.demo / "data"
    sets = {p.name: p for p in sorted((data / "shift").iterdir()) if p.is_dir()} if (data / "shift").is_dir() else {}
    sets["unseen_textures"] = data / "test"
    train = _rgb_paths(data / "train")
    features = MobileNetV2Features()

    def feats(paths: list[Path]) -> np.ndarray:
        step = max(1, len(paths) // a.max_images)
        return features(paths[::step][:a.max_images])

    train_features = feats(train)
    half = len(train_features) // 2
    rows = [("train, first half vs second half (null)", kid_from_features(train_features[:half],
                                                                        train_features[half:]))]
    reference_name = "in_distribution"
    reference = feats(_rgb_paths(sets.pop(reference_name))) if reference_name in sets else train_features
    rows.append((f"{reference_name} vs train", kid_from_features(reference, train_features)))
    for name, folder in sets.items():
        rows.append((f"{name} vs {reference_name}", kid_from_features(feats(_rgb_paths(folder)), reference)))
    print("| comparison | KID (all images) | mean over subsets | 90 % interval |")
    print("|---|---:|---:|---|")
    for label, kid in rows:
        print(f"| {label} | {kid['full']:.4f} | {kid['mean']:.4f} | [{kid['low']:.4f}, {kid['high']:.4f}] |")


if __name__ == "__main__":
    main()
