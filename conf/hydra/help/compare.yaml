defaults: [common, _self_]
app_name: python -m pipeline.compare
header: |-
  python -m pipeline.compare (make compare): the methods side by side on the CPU. Trains every
  method (CeDiRNet-3DoF and the Table IV baselines, conf/method) on the demo's simgen data with
  the same recipe, backbone, input and time budget, scores each run on the held-out set with
  the demo's protocol and writes OUT/compare.md, compare_runs.csv, compare_methods.csv and
  compare.json. Rerunning resumes. Config: conf/compare.yaml; see docs/baselines.md.

  Usage: python -m pipeline.compare [out=DIR] [methods=[...]] [seeds=[...]] [budget_minutes=M] [epochs=auto|N] [key=value ...]

  Examples:
    python -m pipeline.compare
    python -m pipeline.compare methods=[cedirnet,heatmap] seeds=[0,1,2] budget_minutes=10
    python -m pipeline.compare 'demo_overrides=["out=runs/demo_big","generation.train.n=2000"]' out=runs/compare_big
    python -m pipeline.compare 'method_overrides={cedirnet: ["loss.hard_background_gamma=0"]}' out=runs/compare_paper_loss
    python -m pipeline.compare 'peak_windows.centernet=[3]' out=runs/compare_own_windows   # CenterNet's published 3x3 peaks
