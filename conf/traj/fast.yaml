defaults:
  - schema_figure_eight
  - _self_

# (57): figure-eight, period 10 s, as printed.
name: fast
period: 10.0
prep: smooth  # READING §11.3
