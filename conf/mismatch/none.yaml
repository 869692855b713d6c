# The controller's model is the plant (no mismatch; docs/MODEL.md "Model mismatch").
seed: 0
