# @package _global_
# The forecast sweep (issue 6): how the rolling policy degrades from the perfect-foresight
# optimum as forecasts worsen. Run: python -m uamdac -m sweep=forecast
#
# Grid: the noisy forecast's lead-0 spread sigma0 x the look-ahead H (1 h, 3 h, 6 h of
# 10-minute slots) x five noise seeds (replicates, averaged in the figure). sigma keeps
# growing by forecast.growth_per_hour (default 0.1) with lead time, so a longer look-ahead
# sees further but through noisier forecasts. The default forecast is noisy (conf/config.yaml);
# dynamic is scored in every run as the perfect-foresight reference. Figure:
# uamdac.plots.forecast_degradation(results, path) on the gathered results.parquet.
policy:
  names: [dynamic, rolling]
evaluate:
  figures: false
hydra:
  sweeper:
    params:
      forecast.sigma0: 0,0.1,0.2,0.4,0.8
      policy.rolling.horizon_slots: 6,18,36
      forecast.seed: 1,2,3,4,5
