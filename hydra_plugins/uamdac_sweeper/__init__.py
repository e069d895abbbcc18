"""uamdac's Hydra plugins: the colon-range sweeper and the ``uamdac/sweeps/`` config source.

Hydra imports every module of the ``hydra_plugins`` namespace at start-up (in every process),
so these modules import nothing heavy at module level.
"""
