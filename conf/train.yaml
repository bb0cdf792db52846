# python -m training: train a method (default CeDiRNet-3DoF = method=cedirnet; the Table IV
# baselines: method=heatmap, centernet, faster_rcnn, detr, deformable_detr, each with its own
# model=<method>_<backbone>).
# Pick a recipe with experiment=... (pretrain_synthetic, finetune_vicos, the Table II
# ablations, cpu_demo); see docs/training.md.
# _self_ comes first so that the groups and the experiment override this file's values; the
# method comes after model and data, so it can pick its own model and data settings.
defaults:
  - _self_
  - model: mobilenetv2
  - data: synthetic
  - optim: adam_poly
  - localizer: locnet
  - method: cedirnet
  - experiment: null
  - override hydra/help: train   # --help: conf/hydra/help/train.yaml
  - override hydra/job_logging: stdout

name: default            # run name; checkpoints and logs go to run_dir
run_dir: runs/${name}
seed: 0
dataset_root: data/vicos_towels   # the real ViCoS Towel Dataset (finetune experiments)
synthetic_root: outputs/synthetic  # a simgen dataset (pretraining)

# The evaluator handed to the trainer for validation (samples, predictions -> results):
# training never imports the evaluation package itself.
evaluator:
  _target_: evaluation.evaluate_predictions
  _partial_: true

# Arguments of training.train.Trainer (explicit, see its docstring).
trainer:
  epochs: 10
  batch_size: 4
  num_workers: 2
  seed: ${seed}
  device: auto             # auto: the (local) GPU when there is one, else CPU
  amp: auto                # auto: bf16 (or fp16 + GradScaler) on GPU, off on CPU; native: as auto on GPU,
                           # bf16 on a CPU with bf16 units (AVX512-BF16, AMX), else off; bf16: forced
  channels_last: true      # NHWC activations (1.6x on CPU with oneDNN, the tensor-core layout on GPU)
  flush_denormal: true     # CPU: subnormal floats as zero (x86 is 10-100x slower on them; Faster R-CNN 3.4 -> 1.0 s a step)
  resume: auto             # auto: continue from run_dir/last.pt when it exists; true: must; false: start over
  init_from: null          # checkpoint whose model weights start this run (fine-tuning)
  max_minutes: null        # time budget over all resumed segments (CPU runs)
  fit_to_budget: false     # with max_minutes: time the first steps, and end the LR schedule early when its steps do not fit
  max_steps: null          # stop after this global step (smoke tests); the LR schedule spans all epochs
  validate_every_epochs: 1
  checkpoint_every_steps: 500
  log_every_steps: 20
  image_log_every_steps: 500
  peak_threshold: 0.5      # heatmap score of a detection (LocNet peaks at ~1; its held-out best is 0.5)
  eval_size: [768, 768]    # (width, height) of the evaluation resolution (paper: 768x768)
  best_metric: f1@20px
  grad_clip: null
  warmup_steps: 0          # ramp the learning rate up linearly over this many first steps (training/warmup.py); 0: none, as the paper
  ema_decay: null          # e.g. 0.999: deploy an exponential moving average of the weights (warmed up; training/weight_average.py)
  progress: true
  tensorboard: true

# Nothing is written before the config is checked: no Hydra run folder, no log file, no
# ./outputs folder (the checkpoint stores the whole resolved config; logs go to the console).
hydra:
  run:
    dir: .
  output_subdir: null
  job:
    chdir: false
