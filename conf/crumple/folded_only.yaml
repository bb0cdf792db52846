# The ViCoS folded configurations only (1x and 2x folded), for the "folded only" shift set.
# Every class is listed: Hydra merges mappings, so the others must be set to zero.
defaults:
  - vicos
  - _self_
target_classes: {4_table: 0.0, 2_cloth_2_table: 0.0, 2_cloth_1_table: 0.0, 2_table: 0.0, 1_table_1_cloth: 0.0,
                 3_cloth_1_table: 0.0, 1_cloth_1_table_crumpled: 0.0, 2_cloth: 0.0, fold_1x: 1.0, fold_2x: 1.0}
reject_missed_class: true   # a towel that missed both folded classes is rejected and simulated again
