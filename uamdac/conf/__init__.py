"""uamdac's Hydra configs (package data: the primary config and its groups)."""
