# MIL-F-8785C low-altitude turbulence "light": W20 = 15 kt = 7.717 m/s at 6.096 m (20 ft), and the mean
# wind at h = 1 m from the spec's logarithmic profile W20 ln(h/z0)/ln(6.096/z0), z0 = 0.0457 m
# (0.15 ft, Category C) = 4.87 m/s, along inertial +x. wind.mean=[0,0,0] keeps the turbulence alone.
enabled: true
mean: [4.87, 0.0, 0.0]
turbulence: light
