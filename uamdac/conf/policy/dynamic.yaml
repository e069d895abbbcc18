# Score the dynamic MILP only (e.g. for sweeps of its sensitivity).
defaults:
  - default
  - _self_
names: [dynamic]
