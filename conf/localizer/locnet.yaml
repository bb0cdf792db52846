# Learned localizer (frozen): the shipped assets/locnet_v1.pt unless checkpoint is set.
# Its heatmap peaks at about 1; the held-out F1-best peak threshold is stored in the
# checkpoint's metrics["threshold"] (see assets/locnet_v1.json).
_target_: training.localization.build_localizer
kind: locnet
checkpoint: null
