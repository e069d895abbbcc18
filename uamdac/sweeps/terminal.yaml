# @package _global_
# Terminal capacity against lanes on bay_area (issue 11): every finite ops_per_slot of
# regions.csv scaled by 0.5, 0.75, …, 1.5 (network.terminal_scale) × L ∈ {4, 6, 8}, the
# dynamic policy planning with the terminals and dynamic_uncoupled planning without them,
# both scored with them: 15 runs.
#   python -m uamdac -m sweep=terminal
defaults:
  - override /network: bay_area
hydra:
  mode: MULTIRUN
  sweeper:
    params:
      corridor.lanes: 4:8:2
      network.terminal_scale: 0.5:1.5:0.25
    figures:
      x: corridor.lanes
      y: network.terminal_scale
      metrics: [shortfall, terminal_shortfall, waste, objective]
policy:
  names: [dynamic, dynamic_uncoupled]
