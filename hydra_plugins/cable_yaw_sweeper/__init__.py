"""cable-yaw's Hydra sweeper (``hydra/sweeper=cable_yaw``, the default of conf/config.yaml)."""
