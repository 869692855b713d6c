# Perfect sensing (the default): the controllers read the true state.
seed: 0
