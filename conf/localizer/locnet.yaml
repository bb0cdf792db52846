# Learned localizer (frozen): the shipped assets/locnet_v1.pt unless checkpoint is set.
# Its heatmap peaks at about 1; the held-out F1-best peak threshold is stored in the
# checkpoint's metrics["threshold"] (see assets/locnet_v1.json).
_target_: training.localization.build_localizer
kind: locnet
checkpoint: null
# > 0: multiply the heatmap by exp(-distance_gate * excess), where excess is how far (in decades)
# DenseRegNet's own predicted corner distance near the pixel lies beyond gate_free_px: false
# sinks in clutter, where the regressor puts the nearest corner far away, lose their score
# (training/localization/distance_gate.py). 0 keeps the paper's heatmap.
distance_gate: 0.0
gate_free_px: 2.0          # predicted distance (pixels) under which nothing is taken off
gate_window: 9             # odd neighbourhood (pixels) whose nearest predicted distance counts
# true: rescale DenseRegNet's direction vectors to length 1 before the localizer reads them, the
# fields LocNet learned from (training/localization/unit_directions.py); false feeds them as
# predicted (the paper).
unit_directions: false
