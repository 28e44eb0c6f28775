# Glide set-point from guidance to the controller (docs/CONTRACT.md, Setpoint).

# Course modes; same numbers as glider_ros.model.guidance.GlideMode
# no mission: hold the current trim
uint8 MODE_HOLD=0
# thesis course index u = 1: upward straight glide
uint8 MODE_UP=1
# thesis course index u = 2: downward straight glide
uint8 MODE_DOWN=2
# thesis course index u = 3: upward spiral to the surface
uint8 MODE_SPIRAL_UP=3
# initial line-of-sight turn (thesis eq. 4.8) while gliding down
uint8 MODE_TURN=4
# after the target: upward straight glide to the surface (2D)
uint8 MODE_SURFACE=5

# stamp: sim time the set-point was computed; frame_id: base_link_frd
std_msgs/Header header

# one of MODE_*
uint8 mode

# rad: desired glide path angle xi_d, positive up (climb)
float64 xi_d

# m, body FRD: equilibrium movable-mass position r_Pd of the desired glide
geometry_msgs/Vector3 r_p_d

# kg: ballast mass set-point m_bd
float64 m_b_d

# rad: desired heading psi_d, NED yaw (0 = +x_ned north, positive toward east)
float64 psi_d

# true: the controller adds r_P2d += K * wrap(psi_d - psi) (sign per leg) each period
bool hold_heading

# m/rad: heading gain K of thesis eq. 4.8
float64 heading_gain
