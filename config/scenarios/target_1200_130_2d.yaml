# Thesis §4.1.2, Fig. 4.10: ROGUE, guidance to P = (1200, 130) m; thesis passes
# (1201, 129.4) m, about 1.2 m away, then surfaces.
/**:
  ros__parameters:
    scenario:
      name: target_1200_130_2d
      description: "2D guidance to (1200, 130) m, then surface (ROGUE)."
      vehicle_file: rogue_2d.yaml
      model: planar
      time_limit: 8000.0    # s
    initial:
      kind: glide
      xi_deg: -45.0
      position_ned: [0.0, 0.0, 0.0]
    target:
      position_ned: [1200.0, 0.0, 130.0]  # m, NED
