# @package _global_
# How the rolling policy degrades from the perfect-foresight optimum as forecasts worsen:
# the noisy forecast's lead-0 spread sigma0 x the look-ahead H (1 h, 3 h, 6 h of 10-minute
# slots) x five noise seeds (replicates, averaged in the figures): 75 runs.
#   python -m uamdac -m sweep=forecast
# sigma keeps growing by forecast.growth_per_hour (default 0.1) with lead time, so a longer
# look-ahead sees further but through noisier forecasts. dynamic is scored in every run as the
# perfect-foresight reference (the dashed line of forecast_degradation.png).
hydra:
  mode: MULTIRUN
  sweeper:
    params:
      forecast.sigma0: 0,0.1,0.2,0.4,0.8
      policy.rolling.horizon_slots: 6,18,36
      forecast.seed: 1:5
    figures:
      x: forecast.sigma0
      y: policy.rolling.horizon_slots
      policy: rolling
      metrics: [shortfall, deactivations, waste, mean_utilization]
      extra: [forecast_degradation]
policy:
  names: [dynamic, rolling]
