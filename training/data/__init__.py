"""Data for training and validation: canonical datasets as tensors, augmentation, loaders."""

from training.data.augmentation import GeometricAugmentation, PaperAugmentation, ScaleAugmentation, sample_generator
from training.data.dataset import TowelDataset, collate
from training.data.loader import build_loader
from training.data.sampler import EpochSampler

__all__ = ["EpochSampler", "GeometricAugmentation", "PaperAugmentation", "ScaleAugmentation", "TowelDataset",
           "build_loader", "collate", "sample_generator"]
