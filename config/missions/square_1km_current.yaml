# The 1 km square of square_1km.yaml in a 0.1 m/s eastward current, flown on the
# navigator's estimate (crosscurrent_3d: default sensor noise, a fix after each hour of
# diving). The glider surfaces at each waypoint: it begins the climb where the climb's run
# ends at the waypoint, floats, takes a GPS fix (which also measures the depth-averaged
# current), and the waypoint is reached when the fix is within 50 m; else it dives toward it
# again. At the last corner it spirals up inside the proximity cylinder. docs/MISSIONS.md.
mission:
  name: square_1km_current
  description: "The 1 km square in a 0.1 m/s cross current, on the estimate, a fix at each corner."
  scenario: crosscurrent_3d   # base scenario: on the estimate, current 0.1 m/s east, a datum
  arrival_radius: 50.0        # m, for every waypoint without its own
  dive_band: {d_min: 2.0, d_max: 100.0}   # m
  surfacing: {rule: each_waypoint}        # never | each_waypoint | every (every_s)
  loops: 1
  limits: {mission_time: 30000.0}         # s, simulated
  waypoints:
    - {north: 1000.0, east: 0.0, name: A}
    - {north: 1000.0, east: 1000.0, name: B}
    - {north: 0.0, east: 1000.0, name: C}
    - {north: 0.0, east: 0.0, name: D}
