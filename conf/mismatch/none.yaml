# The controller's model is the plant (no mismatch; docs/MODEL.md §18.1).
seed: 0
