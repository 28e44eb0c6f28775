# The aligned 3D mission with actuator limits a real glider has: movable-mass travel
# |r_P1| <= 5 cm, |r_P2| <= 2 cm, ballast capacity 0.8..1.3 kg, pump rate 1 g/s.
/**:
  ros__parameters:
    scenario:
      name: limited_3d
      description: "aligned_3d with mass-travel, ballast-capacity and pump-rate limits."
      vehicle_file: slocum_3d.yaml
      model: 3d
      time_limit: 6000.0
    initial:
      kind: glide
      xi_deg: -30.0
      position_ned: [20.0, 20.0, 0.0]
    target:
      position_ned: [500.0, 60.0, 0.0]
    control:
      limit_actuators: true
      r_p1_max: 0.05        # m
      r_p2_max: 0.02        # m
      m_b_min: 0.8          # kg
      m_b_max: 1.3          # kg
      pump_rate_max: 0.001  # kg/s
