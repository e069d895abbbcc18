# hydra/launcher=slurm_local: the slurm launcher's twin, run by submitit's local executor
# (each run a subprocess of this machine, pickled and gathered exactly as on a cluster), to
# try a cluster sweep without a cluster. Keep its values in step with slurm.yaml.
defaults:
  - submitit_local
timeout_min: 20
cpus_per_task: 1
mem_gb: 2
