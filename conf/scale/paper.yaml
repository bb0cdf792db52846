# @package _global_
# python -m pipeline.reproduce scale=paper (the default): every run as its experiment says
# (ConvNeXt-B; synthetic pretraining at 512x512, ViCoS fine-tuning at 768x768, 10 + 10 epochs).
# Give the synthetic set with 'train_overrides=["synthetic_root=/data/synth12k"]'.
scale:
  name: paper
  pretrain: []            # added to every synthetic-pretraining run (before train_overrides and the row's own)
  finetune: []            # added to every fine-tuning run
  models: {}              # method -> conf/model option replacing its row's model ({}: the rows' own)
  pretraining_data: null  # null: synthetic_root as conf/train.yaml or train_overrides set it
