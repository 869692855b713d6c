"""Controllers: the cooperative layer (§5-§7) on top of one of the attitude layers, DYGC (§8),
GC (§9) or the tilt-prioritized law, selected by ``controller.name`` (cable_yaw/registry.py).
Compiled kernels; no Hydra, files or terminal here."""
