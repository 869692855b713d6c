defaults:
  - schema_figure_eight
  - _self_

# NOT THE PAPER'S: the fast path slowed to a period of 12 s, the fastest at which the Table 4 gains
# held in a prototype (docs/MODEL.md §16). A labelled variant beside Table 6.
name: fast_feasible
period: 12.0
prep: smooth
