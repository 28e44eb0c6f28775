# Actuator command of the controller (thesis eqs. 3.15-3.30), held over one control period.

# stamp: sim time t_k of the START of the control period this command is for; the
# lockstep simulator pairs a command with its step on this stamp.
# frame_id: base_link_frd
std_msgs/Header header

# N, body FRD: control force u = (u1, u2, u3) on the movable point mass
# (planar model: u2 = 0)
geometry_msgs/Vector3 u

# kg/s: ballast pumping rate u4 = d m_b / dt (> 0 takes water in)
float64 u4
