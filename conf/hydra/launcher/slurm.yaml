# @package hydra.launcher
# SLURM through hydra-submitit-launcher: one array task per shard.
#   python -m simgen -m hydra/launcher=slurm shard='range(0,64)' num_shards=64 n=12000 \
#       workers=4 out=/data/synth
# then, when every task has ended:  python -m simgen.finalize /data/synth
# Any field can be overridden on the command line, e.g. hydra.launcher.partition=cpu.
defaults:
  - submitit_slurm

name: simgen
timeout_min: 240          # 12000 samples / 64 shards ~ 190 samples per task; ~1-3 s each with 4 workers
cpus_per_task: 4          # keep workers= equal to this
mem_gb: 8
tasks_per_node: 1
nodes: 1
array_parallelism: 64     # tasks running at once
# A timed-out or preempted task is requeued and resumes where it stopped
# (finished samples are skipped), so requeueing is safe.
max_num_timeout: 3
partition: null
account: null
setup:
  - export MUJOCO_GL=egl  # headless rendering on the compute nodes (osmesa as a fallback)
