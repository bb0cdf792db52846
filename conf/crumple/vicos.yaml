# simgen v2 default: every sample aims at one of the ten ViCoS corner configurations, reached
# by a recipe of manipulation primitives from a towel spread out by hand; a miss is re-planned
# up to max_class_retries times. ViCoS captured the ten equally often; the aim is uniform but
# for the two classes the recipes reach least often (a 600-image demo set at uniform aim:
# fold_2x reached by 33 % of the samples aiming at it, the crumpled class by 39 %, the others
# 67-100 %), which are aimed at more often so that the classes *reached* stay within 5-15 %
# each. simgen 2.4 (400 default samples, seed 7): "3 on cloth, 1 on table" reached by 50 %
# (weight 1.5), "2 on table" at 14 % with misses of other classes landing there (0.8). Override target_classes to aim elsewhere, e.g. folded only:
#   'crumple.target_classes={4_table: 0, ..., fold_1x: 1.0, fold_2x: 1.0}' (list every class)
defaults:
  - mixed
  - _self_
mode_weights: {flat: 0.0, drop: 0.0, hang_drop: 0.0, crumple: 0.0, fold: 0.0, targeted: 1.0}
target_classes: {4_table: 1.0, 2_cloth_2_table: 1.0, 2_cloth_1_table: 1.0, 2_table: 0.8, 1_table_1_cloth: 1.0,
                 3_cloth_1_table: 1.5, 1_cloth_1_table_crumpled: 1.8, 2_cloth: 1.0, fold_1x: 1.0, fold_2x: 2.2}
