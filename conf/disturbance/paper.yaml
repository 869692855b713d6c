# (59) from tau = 5 s. Leading signs of the constants are unrecoverable (Q21): "+" assumed.
enabled: true
