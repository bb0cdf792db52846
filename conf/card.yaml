# python -m simgen.card DATASET [compare=OTHER] [out=DIR]
# Dataset card (card.md, card.json, PNG plots, contact sheets) for any canonical dataset:
# synthetic (simgen) or the real ViCoS Towel Dataset; with compare= both side by side.
defaults:
  - override hydra/job_logging: stdout
  - _self_

dataset: ???           # folder in the canonical layout
compare: null          # optional second dataset, shown beside the first
name: null             # label of `dataset` in tables and legends (default: its folder name)
compare_name: null
out: null              # default: DATASET/card
max_images: null       # read at most this many images per dataset for the mask statistics (evenly spread)
contact_sheet:
  count: 16            # images per contact sheet (evenly spread over the dataset)
  columns: 4
  tile: 256            # tile size in pixels (longer side)

hydra:
  output_subdir: null
  run:
    dir: .
