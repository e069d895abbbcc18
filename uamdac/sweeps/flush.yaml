# @package _global_
# Flush time τ = 0 … 4 slots (0–40 min) at L = 6: what the flush window costs the dynamic
# policy, and how often the flush-blind baselines would break it. Every policy: 5 runs,
# one line per policy.
hydra:
  mode: MULTIRUN
  sweeper:
    params:
      corridor.tau: 0:4
    figures:
      y: policy
      metrics: [shortfall, waste, deactivations, flush_violations]
