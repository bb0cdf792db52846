defaults: [common, _self_]
app_name: python -m pipeline.demo
header: |-
  python -m pipeline.demo (make demo): the whole loop on a CPU. Simulates a synthetic training
  set and a held-out test set with unseen textures (simgen), trains the CPU model
  (experiment=cpu_demo), picks the detection threshold on training images, evaluates the
  held-out set, runs the shift suite and writes OUT/report.md (tables, PR curve, overlay
  gallery). Every step resumes when rerun. Config: conf/demo.yaml; see docs/training.md.

  Usage: python -m pipeline.demo [out=DIR] [generation.train.n=N] [train_overrides=[...]] [key=value ...]

  Examples:
    python -m pipeline.demo
    python -m pipeline.demo out=runs/small generation.train.n=100 generation.test.n=20 shift_suite.enabled=false
    python -m pipeline.demo budget_minutes=null 'train_overrides=["experiment=cpu_demo","trainer.max_minutes=25"]'
    (budget_minutes, 30 by default, caps training at what generation left of the whole run)
