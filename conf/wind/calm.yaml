# Still air: no mean wind, no turbulence; only the drag of the bodies' own motion through the air.
enabled: true
mean: [0.0, 0.0, 0.0]
turbulence: none
