"""CeDiRNet-3DoF training: models, targets, losses, localization, loops and inference."""
