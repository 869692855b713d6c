"""cable-yaw's subclass of Hydra's Optuna sweeper (``hydra/sweeper=cable_yaw_optuna``)."""
