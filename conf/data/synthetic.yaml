# A simgen dataset in the canonical layout (paper: 12,000 images at 512x512, RGB-D).
# Validation uses a second synthetic dataset when val.root is set (val: null disables it).
channels: rgbd
depth_encoding: absolute   # absolute (paper: metres / max_depth_m) | table_height (height above the fitted table)
size: 512                  # an int (square; the short side under short_side) or [width, height] (stretch)
# stretch (paper: every frame to size x size) | short_side (short side to size, aspect kept;
# training takes random size x size crops, inference runs the whole frame): docs/training.md
resize: stretch
train:
  _target_: training.data.TowelDataset
  root: ${synthetic_root}
  split: all
  size: ${data.size}
  resize: ${data.resize}
  channels: ${data.channels}
  seed: ${seed}
  max_depth_m: 2.0
  depth_encoding: ${data.depth_encoding}
  cache_dir: null
  limit: null
  geometric: null          # flips/transposition (not in the paper; see training.data.GeometricAugmentation)
  scale: null              # a random zoom before the crop (not in the paper; training.data.ScaleAugmentation), needs crop
  crop: true               # short_side only: random size x size windows (a batch needs one shape)
  crop_size: null          # the window's side when smaller than size (null: size): detail of a large frame, step cost of a small one
  # draw weights by tag, e.g. {configuration: {fold_1x: 2.0, fold_2x: 2.0}}: those samples twice as often
  # (an epoch is then as many draws, with replacement; training.data.dataset.tag_weights). null: each once
  sample_weights: null
  augmentation:
    _target_: training.data.PaperAugmentation
    blur_probability: 0.5
    blur_sigma: [0.5, 2.0]
    jitter_probability: 0.5
    brightness: 0.3
    contrast: 0.3
    saturation: 0.3
    hue: 0.3
val: null
