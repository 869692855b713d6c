"""Controllers: the cooperative layer (§5-§7) on top of one of two attitude layers, DYGC (§8) or
GC (§9), selected by ``controller.name``. Compiled kernels; no Hydra, files or terminal here."""
