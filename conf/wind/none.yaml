# No wind, no aerodynamic drag (the default: today's runs).
enabled: false
