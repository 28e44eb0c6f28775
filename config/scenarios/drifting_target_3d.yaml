# aligned_3d toward a target fixed in the water (a drifter, a tagged water mass) that drifts
# with a uniform 0.14 m/s current: guidance flies in the water frame, so through the water
# the glider flies exactly the still-water aligned_3d, and over ground that track plus
# v_c·t (Galilean invariance, test/test_current_dynamics.py and test/test_graph_currents.py).
/**:
  ros__parameters:
    scenario:
      name: drifting_target_3d
      description: "aligned_3d toward a target drifting with a 0.14 m/s current."
      vehicle_file: slocum_3d.yaml
      model: 3d
      time_limit: 6000.0    # s
    initial:
      kind: glide
      xi_deg: -45.0         # deg (laterally unstable glide, pitfall 7 of docs/PITFALLS.md: left at once)
      position_ned: [20.0, 20.0, 0.0]
      yaw_offset_deg: 0.0   # facing the target
    target:
      position_ned: [500.0, 60.0, 0.0]    # m, NED, on the surface, where the water is at t = 0
    current:
      kind: uniform
      north: 0.07           # m/s
      east: -0.12           # m/s
      target_drifts: true   # the target moves with the water; no crab angle
