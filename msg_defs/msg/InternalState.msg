# Internal actuator state of the glider (thesis ch. 2), published by the simulator.
# All vectors are in the thesis body frame FRD (e1 forward, e2 right wing, e3 down),
# origin at the centre of buoyancy, so the numbers are the thesis' r_P etc. directly.

# stamp: sim time of the state; frame_id: base_link_frd
std_msgs/Header header

# m, body FRD: position r_P of the movable point mass m_p
geometry_msgs/Vector3 r_p

# m/s, body FRD: velocity of the movable mass relative to the body (d r_P / dt)
geometry_msgs/Vector3 r_p_dot

# kg: ballast mass m_b
float64 m_b

# kg/s: ballast rate d m_b / dt (the applied u4)
float64 m_b_dot

# kg: excess (net) mass m_0 = m_h + m_p + m_b - m (thesis eq. 2.2); > 0 sinks
float64 m_0
