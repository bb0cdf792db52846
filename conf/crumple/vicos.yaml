# simgen v2 default: every sample aims at one of the ten ViCoS corner configurations, reached
# by a recipe of manipulation primitives from a towel spread out by hand; a miss is re-planned
# up to max_class_retries times (class_retries per class). ViCoS captured the ten equally
# often. The recipes reach some classes far less often than others, and their misses land in
# other classes, so the aim is not uniform. simgen 2.4 (400 default samples, seed 7):
# "3 on cloth, 1 on table" reached by 50 % (weight 1.5), "2 on table" at 14 % with misses of
# other classes landing there (0.8); fold_2x (2.2) and the crumpled class (1.8) are reached
# least. simgen 2.5: the crumpled class and "2 on cloth" were reached by 14 % and 50 % of the
# samples aiming at them at seed 0 (2.0 % and 4.0 % of 400 samples), so their misses are
# re-planned more often (class_retries). Weights fitted to even the reached classes out
# (`python -m simgen.card DIR` prints them; docs/simgen.md, "Reaching a class") met the class
# shares at seeds 0 and 7 too, but aimed so much more at the costly folded and crumpled classes
# that a sample cost 1.22 s of CPU instead of 0.90 (benchmarks/bench_simgen.py --n 96).
# Override target_classes to aim elsewhere, e.g. folded only:
#   'crumple.target_classes={4_table: 0, ..., fold_1x: 1.0, fold_2x: 1.0}' (list every class)
defaults:
  - mixed
  - _self_
mode_weights: {flat: 0.0, drop: 0.0, hang_drop: 0.0, crumple: 0.0, fold: 0.0, targeted: 1.0}
target_classes: {4_table: 1.0, 2_cloth_2_table: 1.0, 2_cloth_1_table: 1.0, 2_table: 0.8, 1_table_1_cloth: 1.0,
                 3_cloth_1_table: 1.5, 1_cloth_1_table_crumpled: 1.8, 2_cloth: 1.0, fold_1x: 1.0, fold_2x: 2.2}
class_retries: {1_cloth_1_table_crumpled: 6, 2_cloth: 5, fold_2x: 6}
