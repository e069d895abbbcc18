"""uamdac's Hydra plugins: the sweep engine's Sweeper (``hydra/sweeper=uamdac``) and the
``uamdac/sweeps/`` config source, both on Hydra's public plugin interfaces.

Hydra imports every module of the ``hydra_plugins`` namespace at start-up (in every process),
so these modules import nothing heavy at module level.
"""
