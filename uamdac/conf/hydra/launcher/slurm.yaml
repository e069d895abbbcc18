# hydra/launcher=slurm: each run of a sweep becomes one task of a SLURM job array
# (hydra-submitit-launcher); this process waits on the login node and gathers results.parquet.
# Any key of submitit_slurm can be set on the command line, e.g.
#   python -m uamdac -m sweep=sensitivity hydra/launcher=slurm hydra.launcher.partition=cpu
defaults:
  - submitit_slurm
partition: null        # null: the cluster's default partition
account: null          # --account, where the cluster bills by project
timeout_min: 20        # per run; a run takes seconds, the limit only stops a hung solve
cpus_per_task: 1       # one run is one single-threaded HiGHS solve (solver.threads=1)
mem_gb: 2
array_parallelism: 64  # runs in flight at once
