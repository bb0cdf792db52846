# The paper's optimiser: Adam, lr 1e-4, polynomial decay (power 0.9) stepped per iteration
# over the whole planned run. total_iters is filled in by the trainer.
optimizer:
  _target_: torch.optim.Adam
  lr: 1.0e-4
  weight_decay: 0.0
scheduler:
  _target_: torch.optim.lr_scheduler.PolynomialLR
  power: 0.9
