# python -m simgen.contact_sheet DATASET [count=16 columns=4 tile=256 out=PNG]
defaults:
  - override hydra/job_logging: stdout
  - _self_

dataset: ???
out: null              # default: DATASET/contact_sheet.png
count: 16
columns: 4
tile: 256

hydra:
  output_subdir: null
  run:
    dir: .
