# hydra/launcher=two_cores (the default, selected in uamdac/conf/config.yaml): Hydra's joblib
# launcher with one worker process per core of the 2-core machine. n_jobs lives here rather
# than in config.yaml so that hydra/launcher=slurm (which has no n_jobs) composes too.
defaults:
  - joblib
n_jobs: 2
