# Thesis §4.1.2, Fig. 4.8: ROGUE, sector-of-sight guidance to P = (700, 100) m (x, depth)
# between depth bounds 1 and 200 m with a +-30 deg sector; thesis closest approach
# (700.6, 99.35) m, about 1 m. After the target the glider glides up to the surface.
/**:
  ros__parameters:
    scenario:
      name: target_700_100_2d
      description: "2D guidance to (700, 100) m, then surface (ROGUE)."
      vehicle_file: rogue_2d.yaml
      model: planar
      time_limit: 5000.0    # s
    initial:
      kind: glide
      xi_deg: -45.0
      position_ned: [0.0, 0.0, 0.0]
    target:
      position_ned: [700.0, 0.0, 100.0]   # m, NED: x north, y (unused in 2D), z depth
