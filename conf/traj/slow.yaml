defaults:
  - schema_figure_eight
  - _self_

# (56): figure-eight, period 20 s.
name: slow
period: 20.0
prep: smooth  # READING §11.3 (C^3 preparatory phase; literal: uniform acceleration)
