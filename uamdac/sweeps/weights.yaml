# @package _global_
# Objective-weight trade-offs (C_u, C_s, C_w) of the dynamic policy with C_u = 1: switching
# friction C_s ∈ {0, 0.05, 0.1, 0.5, 1} × waste weight C_w ∈ {0, 0.01, 0.05}: 15 runs.
# The paper's weights are (1, 0.1, 0.01).
hydra:
  mode: MULTIRUN
  sweeper:
    params:
      policy.c_s: 0,0.05,0.1,0.5,1
      policy.c_w: 0,0.01,0.05
    figures:
      metrics: [shortfall, deactivations, waste, mean_utilization]
policy:
  names: [dynamic]
  c_u: 1.0
