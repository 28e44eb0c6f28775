# Thesis §4.1.2, Figs. 4.5–4.7: ROGUE in the vertical plane, no target. Starts on the
# xi = -45 deg equilibrium (m_b = 1.354 kg, r_P3 = 0.04 m), holds it 10 s, switches to
# -30 deg (only r_P1 moves, thesis: ~17 s and ~1.8 cm), then at 40 s to +30 deg (ballast
# 0.646 kg, m_0 keeps its magnitude). Run: glider-headless switch_2d
/**:
  ros__parameters:
    scenario:
      name: switch_2d
      description: "Glide switches -45 -> -30 -> +30 deg in the vertical plane (ROGUE)."
      vehicle_file: rogue_2d.yaml
      model: planar
      time_limit: 100.0     # s
    initial:
      kind: glide
      xi_deg: -45.0         # deg, thesis initial equilibrium
      position_ned: [0.0, 0.0, 0.0]
    schedule:
      t: [0.0, 10.0, 40.0]          # s, start of each glide
      xi_deg: [-45.0, -30.0, 30.0]  # deg
