# @package _global_
# The lane-count sweep of the paper's Fig. 5: L = 2 … 10 under the dynamic policy at the
# default capture rate (p_c = 0.3 with trip-level demand, issue 3), τ = 2, K = 6: 9 runs.
# Person-hours and door-to-door minutes need that trip-level demand; until it lands the sweep
# reports the aircraft-level metrics.
hydra:
  mode: MULTIRUN
  sweeper:
    params:
      corridor.lanes: 2:10
policy:
  names: [dynamic]
corridor:
  tau: 2
  capacity: 6
