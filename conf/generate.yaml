# python -m simgen: generate a synthetic towel dataset in the canonical layout.
# Sample i of a run is a pure function of (seed, i) and the groups below.
defaults:
  - towel: flexcomp
  - scene: room
  - crumple: vicos
  - lights: random
  - textures: procedural
  - camera: default
  - render: default
  - preset: null
  - override hydra/job_logging: stdout   # no log file and no ./outputs/<date>/ folder per run
  - override hydra/help: generate   # --help: conf/hydra/help/generate.yaml
  - _self_

n: 8            # number of samples (indices 0 .. n-1)
out: outputs/synthetic
seed: 0
# Renders of each simulated towel configuration: view v of configuration c is sample c * V + v.
# Each view draws its own camera (frame, distance, angle), lights, towel and table textures,
# hard-negative placement and sensor effects; the physics (the slow part) is shared, as ViCoS
# photographed each towel configuration under 8 lights. 1: every sample simulated anew.
views_per_configuration: 4
shard: 0        # this process generates samples of configurations c with c % num_shards == shard
num_shards: 1
workers: 1      # local worker processes
start: 0        # first sample index (lets several runs extend one dataset)
max_attempts: 5 # attempts per index before it is recorded as failed (rejections are counted by reason)
index_every_s: 60  # rebuild annotations.json/manifest.json this often, so a killed run stays consistent
progress: true  # tqdm progress bar (samples/s, ETA)

# The sampler object, built by hydra.utils.instantiate from the groups above.
sampler:
  _target_: simgen.sampler.TowelSampler
  towel: ${towel}
  scene: ${scene}
  crumple: ${crumple}
  lights: ${lights}
  textures: ${textures}
  camera: ${camera}
  render: ${render}
  views_per_configuration: ${views_per_configuration}

hydra:
  output_subdir: null
  run:
    dir: .
