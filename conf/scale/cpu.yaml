# @package _global_
# python -m pipeline.reproduce scale=cpu: every row of a table at CPU scale (2 cores), e.g. on the
# ViCoS-layout stand-in (docs/standin.md). The recipe of conf/experiment/cpu_demo.yaml (ImageNet
# MobileNetV2 from the offline wheel, RGB-D with depth as height above the table, short side 256,
# 256x256 random crops, flips, lr 5e-4) with short schedules sized so each poly schedule runs to
# its end inside its budget on an idle 2-core machine (0.42 s a step, the demo's measured rate
# for this recipe): pretraining 6 epochs of 200 synthetic images (300 steps, ~2.1 min),
# fine-tuning the paper's 10 epochs of the train split (the stand-in's 128 images at
# n_per_folder=4: 320 steps, ~2.2 min). max_minutes is a safety net: on a busy machine a run
# stops there with its schedule unfinished. Fine-tuning does not validate (the test split is
# scored afterwards; last.pt is the checkpoint). Table II: 5 pretraining + 7 fine-tuning runs
# and the scoring, ~29 min, plus ~3 min to generate the pretraining set when it is missing.
# Evaluation as at paper scale (the short side measured at 768: a 455x256 frame is scored at
# 1365x768, so 20 px is 6.7 px of the frame, as 20 px of 768x768 is ~6.7 px of a 256-row
# frame of the paper's 1920x1080).
# Its own runs folder, so CPU-scale runs are never taken for finished paper-scale ones.
runs_root: runs/cpu
out: ${runs_root}/reproduce/${table}
scale:
  name: cpu
  pretrain: [model=mobilenetv2, data.size=256, data.resize=short_side, data.depth_encoding=table_height,
             "data.train.geometric={_target_:training.data.GeometricAugmentation}", data.train.limit=200,
             optim.optimizer.lr=5.0e-4, trainer.epochs=6, trainer.max_minutes=3, trainer.num_workers=1,
             trainer.eval_size=null, trainer.checkpoint_every_steps=100, trainer.image_log_every_steps=0]
  finetune: [model=mobilenetv2, data.size=256, data.resize=short_side, data.depth_encoding=table_height,
             "data.train.geometric={_target_:training.data.GeometricAugmentation}", data.val=null,
             optim.optimizer.lr=5.0e-4, trainer.epochs=10, trainer.max_minutes=3, trainer.num_workers=1,
             trainer.eval_size=null, trainer.checkpoint_every_steps=100, trainer.image_log_every_steps=0]
  # Each method's CPU-scale model (conf/model/), in place of its row's paper-scale one: the
  # offline ImageNet MobileNetV2 for every method, as in make compare.
  models: {cedirnet: mobilenetv2, heatmap: heatmap_mobilenetv2, centernet: centernet_mobilenetv2,
           faster_rcnn: faster_rcnn_mobilenetv2, detr: detr_mobilenetv2,
           deformable_detr: deformable_detr_mobilenetv2}
  # The synthetic pretraining set: the demo's training set (make demo) when it holds >= n images,
  # else n images generated into fallback (resumable), with the demo's generation settings and
  # the training texture bins (the stand-in uses the held-out test bins).
  pretraining_data:
    root: runs/demo/data/train
    fallback: ${runs_root}/pretrain_data
    n: 200
    seed: 1
    workers: 2
    overrides: [textures.split=train, camera.short_side=256, preset=fast, crumple.settle.speed_threshold_m_s=0.12,
                crumple.settle.max_time_s=6]
