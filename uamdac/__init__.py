"""uamdac: dynamic lane allocation in urban-air-mobility corridors."""

__version__ = "0.1.0"
