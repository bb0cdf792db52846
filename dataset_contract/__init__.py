"""The dataset contract shared by simgen, training and evaluation.

Every package reads and writes towel datasets through this module only, so the real
ViCoS Towel Dataset and our synthetic datasets stay interchangeable. See docs/formats.md.
"""

from dataset_contract.angles import approach_angle, approach_point
from dataset_contract.errors import DatasetError
from dataset_contract.predictions import ImagePrediction, read_predictions, write_predictions
from dataset_contract.reader import Sample, load_depth_mm, load_rgb, normalise_depth, open_dataset
from dataset_contract.splits import Split, filter_samples

__all__ = [
    "DatasetError",
    "ImagePrediction",
    "Sample",
    "Split",
    "approach_angle",
    "approach_point",
    "filter_samples",
    "load_depth_mm",
    "load_rgb",
    "normalise_depth",
    "open_dataset",
    "read_predictions",
    "write_predictions",
]
