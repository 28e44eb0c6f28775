# ruff: noqa: N806  (thesis symbols: J1, V, D, L, F, Z ...)
"""numba-compiled closed loop: the scalar loop of :mod:`glider_ros.model.simulate`, statement
for statement, on float64 arrays.

Each function is the compiled twin of one scalar function and keeps its order of floating-point
operations, so the two loops agree to rounding (closest approach and surfacing point within
1e-6 m, events at the same steps; ``test/test_fast_loop.py``):

=====================  ==============================================================
here                   scalar reference
=====================  ==============================================================
``rhs3d``              ``dynamics.rhs3d`` (thesis eqs. 2.3–2.31)
``rhs_planar``         ``dynamics.rhs_planar`` (eqs. 2.32–2.45)
``step3d``             ``integrate.step3d`` (RK4, quaternion renormalised per substep)
``step_planar``        ``integrate.step_planar``
``fz3d``/``fz_planar`` ``control.closed_form_fz3d`` / ``closed_form_fz_planar`` (3.22–3.30)
``command``            ``control.Controller.command`` (eqs. 3.18, 3.27, 3.33–3.35, 4.8)
``guidance3d``         ``guidance.Guidance3D.update`` (eqs. 4.1, 4.6–4.8)
``guidance2d``         ``guidance.Guidance2D.update`` (eqs. 4.1–4.5)
``guidance_schedule``  ``guidance.ScheduleGuidance.update``
``run_loop``           ``simulate.Mission.run`` (one row per control period)
=====================  ==============================================================

Packed arrays (built by :mod:`glider_ros.model.fast.loop`):

* ``veh`` = ``Vehicle.coeffs`` (21) followed by ``Vehicle.accel_gain_consts`` (6);
* ``ctl`` = K_p1, K_d1, K_p2, K_d2, K_p3, K_d3, K_pm, heading_r_p2_max, limit_actuators,
  r_p1_max, r_p2_max, m_b_min, m_b_max, pump_rate_max (``CTL_*`` indices);
* ``gcf`` = guidance constants (``G_*`` indices, SI and rad);
* a set-point ``sp`` = mode, ξ_d, r_Pd1, r_Pd2, r_Pd3, m_bd, ψ_d, hold_heading, K (``SP_*``);
* ``table`` (3, 5): down, up, spiral glides as ξ, r_P1, r_P2, r_P3, m_b;
* ``gst`` = guidance memory (``S_*`` indices); ``target`` (3,) NED m;
* ``water`` = the guidance's uniform current estimate (``W_*`` indices; W_VALID 0: none);
* ``events`` (n, 8): step, kind (``EV_*``), six figures (``loop.event_from_row``).
"""

from __future__ import annotations

import math

import numba
import numpy as np
from numba.core.caching import FunctionCache


def _can_cache() -> bool:
    """Whether numba finds a writable directory to cache this file's compiled functions in
    (``NUMBA_CACHE_DIR``, numba's own variable; else ``__pycache__`` beside the source; else
    the user's cache directory, as for a read-only install). Without one a ``cache=True``
    function cannot even be defined: the loop is then compiled in every process."""
    try:
        FunctionCache(_can_cache)
    except RuntimeError:  # numba: "no locator available"
        return False
    return True


CACHED = _can_cache()
_JIT = {"cache": CACHED, "nogil": True, "error_model": "numpy"}

# --- indices of the packed arrays (module docstring)
CTL_K_P1, CTL_K_D1, CTL_K_P2, CTL_K_D2, CTL_K_P3, CTL_K_D3, CTL_K_PM, CTL_HEAD_MAX = range(8)
CTL_LIMIT, CTL_R1_MAX, CTL_R2_MAX, CTL_MB_MIN, CTL_MB_MAX, CTL_PUMP_MAX = range(8, 14)
N_CTL = 14
(G_D_MIN, G_D_MAX, G_CYL_R, G_TURN_TOL, G_TURN_RATE_TOL, G_SURFACE, G_HEAD_GAIN, G_REACH,
 G_THETA_V1, G_THETA_V2, G_T_END) = range(11)  # fmt: skip
N_GCF = 11
SP_MODE, SP_XI, SP_R1, SP_R2, SP_R3, SP_MB, SP_PSI, SP_HOLD, SP_GAIN = range(9)
N_SP = 9
(S_STATE, S_MODE, S_U0, S_TURNING, S_PREV_VALID, S_PREV_T, S_PREV_PSI, S_HAS_SP,
 S_ALONG, S_PREV_RANGE, S_SCHED_I, S_UNREACHABLE) = range(12)  # fmt: skip
N_GST = 12
# the guidance's current estimate (uniform): valid, north, east (m/s), water speed U (m/s),
# least speed made good (m/s)
W_VALID, W_NORTH, W_EAST, W_SPEED, W_MIN_MADE_GOOD = range(5)
N_WATER = 5
BAND_SAMPLES = 11  # current_guidance.BAND_SAMPLES

# guidance kinds
KIND_3D, KIND_2D, KIND_SCHEDULE = 0, 1, 2
# GlideMode / MissionState numbers (glider_ros.model.guidance)
HOLD, UP, DOWN, SPIRAL_UP, TURN, SURFACE = 0, 1, 2, 3, 4, 5
IDLE, TRANSIT, SURFACING, COMPLETE = 0, 1, 2, 3
# event kinds (GuidanceEvent.kind, in this order)
EVENT_KINDS = ("target_set", "mode", "boundary", "target_reached", "cylinder_entered",
               "turn_complete", "surfaced", "switch", "schedule_end",
               "unreachable_against_current")
(EV_MODE, EV_BOUNDARY, EV_REACHED, EV_CYLINDER, EV_TURN, EV_SURFACED, EV_SWITCH, EV_END,
 EV_UNREACHABLE) = range(1, 10)  # fmt: skip
N_EV_COLS = 8
EVENTS_PER_UPDATE = 3  # the most events one guidance update emits


# ----------------------------------------------------------------------------- dynamics


@numba.njit(**_JIT)
def rhs3d(x, u1, u2, u3, u4, veh, cn, ce, out):
    """dX3/dt into ``out`` (``dynamics.rhs3d``); (cn, ce) a uniform current (m/s, NED)
    added to the position rate."""
    q0, q1, q2, q3 = x[3], x[4], x[5], x[6]
    w1, w2, w3 = x[7], x[8], x[9]
    v1, v2, v3 = x[10], x[11], x[12]
    r1, r2, r3 = x[13], x[14], x[15]
    p1, p2, p3 = x[16], x[17], x[18]
    m_b = x[19]
    m1, m2, m3, J1, J2, J3, mbar, m0_fixed, g = (veh[0], veh[1], veh[2], veh[3], veh[4],
                                                  veh[5], veh[6], veh[7], veh[8])
    KD0, KD, KL0, KL, Kb, KM0, KM, KMY, KMR = (veh[9], veh[10], veh[11], veh[12], veh[13],
                                               veh[14], veh[15], veh[16], veh[17])
    Kq1, Kq2, Kq3 = veh[18], veh[19], veh[20]
    m0 = m0_fixed + m_b  # eq. 2.2
    R11 = 1.0 - 2.0 * (q2 * q2 + q3 * q3)
    R12 = 2.0 * (q1 * q2 - q0 * q3)
    R13 = 2.0 * (q1 * q3 + q0 * q2)
    R21 = 2.0 * (q1 * q2 + q0 * q3)
    R22 = 1.0 - 2.0 * (q1 * q1 + q3 * q3)
    R23 = 2.0 * (q2 * q3 - q0 * q1)
    k1 = 2.0 * (q1 * q3 - q0 * q2)
    k2 = 2.0 * (q2 * q3 + q0 * q1)
    k3 = 1.0 - 2.0 * (q1 * q1 + q2 * q2)
    vxz2 = v1 * v1 + v3 * v3
    V2 = vxz2 + v2 * v2
    if V2 > 0.0:  # eqs. 2.23–2.31
        V = math.sqrt(V2)
        vxz = math.sqrt(vxz2)
        alpha = math.atan2(v3, v1)
        beta = math.atan2(v2, vxz)
        if vxz > 0.0:
            ca, sa = v1 / vxz, v3 / vxz
        else:
            ca, sa = 1.0, 0.0
        cb, sb = vxz / V, v2 / V
        D = (KD0 + KD * alpha * alpha) * V2
        L = (KL0 + KL * alpha) * V2
        SF = -Kb * beta * V2
        Fe1 = -D * ca * cb - SF * ca * sb + L * sa
        Fe2 = -D * sb + SF * cb
        Fe3 = -D * sa * cb - SF * sa * sb - L * ca
        Te1 = (KMR * beta + Kq1 * w1) * V2
        Te2 = (KM0 + KM * alpha + Kq2 * w2) * V2
        Te3 = (KMY * beta + Kq3 * w3) * V2
    else:
        Fe1 = Fe2 = Fe3 = Te1 = Te2 = Te3 = 0.0
    a1 = m1 * v1 + p1  # eq. 2.19
    a2 = m2 * v2 + p2
    a3 = m3 * v3 + p3
    m0g = m0 * g
    F1 = a2 * w3 - a3 * w2 + m0g * k1 + Fe1 - u1
    F2 = a3 * w1 - a1 * w3 + m0g * k2 + Fe2 - u2
    F3 = a1 * w2 - a2 * w1 + m0g * k3 + Fe3 - u3
    h1 = J1 * w1 + r2 * p3 - r3 * p2  # eq. 2.20
    h2 = J2 * w2 + r3 * p1 - r1 * p3
    h3 = J3 * w3 + r1 * p2 - r2 * p1
    c1 = w2 * r3 - w3 * r2
    c2 = w3 * r1 - w1 * r3
    c3 = w1 * r2 - w2 * r1
    mg = mbar * g
    T1 = (h2 * w3 - h3 * w2 + (m2 - m3) * v2 * v3 + c2 * p3 - c3 * p2
          + mg * (r2 * k3 - r3 * k2) + Te1 - (r2 * u3 - r3 * u2))
    T2 = (h3 * w1 - h1 * w3 + (m3 - m1) * v3 * v1 + c3 * p1 - c1 * p3
          + mg * (r3 * k1 - r1 * k3) + Te2 - (r3 * u1 - r1 * u3))
    T3 = (h1 * w2 - h2 * w1 + (m1 - m2) * v1 * v2 + c1 * p2 - c2 * p1
          + mg * (r1 * k2 - r2 * k1) + Te3 - (r1 * u2 - r2 * u1))
    out[0] = R11 * v1 + R12 * v2 + R13 * v3 + cn  # eq. 2.4 (+ uniform current)
    out[1] = R21 * v1 + R22 * v2 + R23 * v3 + ce
    out[2] = k1 * v1 + k2 * v2 + k3 * v3
    out[3] = -0.5 * (q1 * w1 + q2 * w2 + q3 * w3)  # eq. 2.3
    out[4] = 0.5 * (q0 * w1 + q2 * w3 - q3 * w2)
    out[5] = 0.5 * (q0 * w2 + q3 * w1 - q1 * w3)
    out[6] = 0.5 * (q0 * w3 + q1 * w2 - q2 * w1)
    out[7] = T1 / J1  # eq. 2.5
    out[8] = T2 / J2
    out[9] = T3 / J3
    out[10] = F1 / m1  # eq. 2.6
    out[11] = F2 / m2
    out[12] = F3 / m3
    out[13] = p1 / mbar - v1 - c1  # eq. 2.7
    out[14] = p2 / mbar - v2 - c2
    out[15] = p3 / mbar - v3 - c3
    out[16] = u1  # eq. 2.8
    out[17] = u2
    out[18] = u3
    out[19] = u4  # eq. 2.9


@numba.njit(**_JIT)
def rhs_planar(x, u1, u3, u4, veh, cn, out):
    """dX2/dt into ``out`` (``dynamics.rhs_planar``); ``cn`` a uniform along-track current
    (m/s) added to ẋ."""
    theta, w2, v1, v3, r1, r3, p1, p3, m_b = (x[2], x[3], x[4], x[5], x[6], x[7], x[8],
                                              x[9], x[10])
    m1, m3, J2, mbar, m0_fixed, g = veh[0], veh[2], veh[4], veh[6], veh[7], veh[8]
    KD0, KD, KL0, KL, KM0, KM, Kq2 = veh[9], veh[10], veh[11], veh[12], veh[14], veh[15], veh[19]
    m0 = m0_fixed + m_b  # eq. 2.2
    cth, sth = math.cos(theta), math.sin(theta)
    V2 = v1 * v1 + v3 * v3
    if V2 > 0.0:
        V = math.sqrt(V2)
        alpha = math.atan2(v3, v1)  # eq. 2.30
        ca, sa = v1 / V, v3 / V
        D = (KD0 + KD * alpha * alpha) * V2  # eq. 2.43
        L = (KL0 + KL * alpha) * V2  # eq. 2.44
        M_DL = (KM0 + KM * alpha + Kq2 * w2) * V2  # eq. 2.45
    else:
        ca, sa, D, L, M_DL = 1.0, 0.0, 0.0, 0.0, 0.0
    out[0] = v1 * cth + v3 * sth + cn  # eq. 2.32
    out[1] = -v1 * sth + v3 * cth  # eq. 2.33
    out[2] = w2  # eq. 2.34
    out[3] = ((m3 - m1) * v3 * v1 - mbar * g * (r1 * cth + r3 * sth) + M_DL
              - w2 * (r1 * p1 + r3 * p3) - r3 * u1 + r1 * u3) / J2  # eq. 2.35 + NOTES 1
    out[4] = (-m3 * v3 * w2 - p3 * w2 - m0 * g * sth + L * sa - D * ca - u1) / m1  # eq. 2.36
    out[5] = (m1 * v1 * w2 + p1 * w2 + m0 * g * cth - L * ca - D * sa - u3) / m3  # eq. 2.37
    out[6] = p1 / mbar - v1 - r3 * w2  # eq. 2.38
    out[7] = p3 / mbar - v3 + r1 * w2  # eq. 2.39
    out[8] = u1  # eq. 2.40
    out[9] = u3  # eq. 2.41
    out[10] = u4  # eq. 2.42


@numba.njit(**_JIT)
def step3d(x, u1, u2, u3, u4, h, n, veh, cn, ce, wk):
    """Advance X3 in place by ``h`` s with ``n`` RK4 substeps (``integrate.step3d``);
    ``wk`` a (5, 20) work array."""
    dt = h / n
    half = 0.5 * dt
    sixth = dt / 6.0
    k1, k2, k3, k4, xs = wk[0], wk[1], wk[2], wk[3], wk[4]
    m = x.shape[0]
    for _ in range(n):
        rhs3d(x, u1, u2, u3, u4, veh, cn, ce, k1)
        for i in range(m):
            xs[i] = x[i] + half * k1[i]
        rhs3d(xs, u1, u2, u3, u4, veh, cn, ce, k2)
        for i in range(m):
            xs[i] = x[i] + half * k2[i]
        rhs3d(xs, u1, u2, u3, u4, veh, cn, ce, k3)
        for i in range(m):
            xs[i] = x[i] + dt * k3[i]
        rhs3d(xs, u1, u2, u3, u4, veh, cn, ce, k4)
        for i in range(m):
            x[i] = x[i] + sixth * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i])
        q0, q1, q2, q3 = x[3], x[4], x[5], x[6]
        s = 1.0 / math.sqrt(q0 * q0 + q1 * q1 + q2 * q2 + q3 * q3)
        x[3], x[4], x[5], x[6] = q0 * s, q1 * s, q2 * s, q3 * s


@numba.njit(**_JIT)
def step_planar(x, u1, u3, u4, h, n, veh, cn, wk):
    """Advance X2 in place by ``h`` s with ``n`` RK4 substeps (``integrate.step_planar``)."""
    dt = h / n
    half = 0.5 * dt
    sixth = dt / 6.0
    k1, k2, k3, k4, xs = wk[0], wk[1], wk[2], wk[3], wk[4]
    m = x.shape[0]
    for _ in range(n):
        rhs_planar(x, u1, u3, u4, veh, cn, k1)
        for i in range(m):
            xs[i] = x[i] + half * k1[i]
        rhs_planar(xs, u1, u3, u4, veh, cn, k2)
        for i in range(m):
            xs[i] = x[i] + half * k2[i]
        rhs_planar(xs, u1, u3, u4, veh, cn, k3)
        for i in range(m):
            xs[i] = x[i] + dt * k3[i]
        rhs_planar(xs, u1, u3, u4, veh, cn, k4)
        for i in range(m):
            x[i] = x[i] + sixth * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i])


# ----------------------------------------------------------------------------- controller


@numba.njit(**_JIT)
def fz3d(x, veh, zf):
    """Z (zf[0:3]) and the symmetric F (zf[3:9] = F11, F12, F13, F22, F23, F33) of
    r̈_P = Z + F u, thesis eqs. 3.22–3.23 (``control.closed_form_fz3d``)."""
    q0, q1, q2, q3 = x[3], x[4], x[5], x[6]
    w1, w2, w3 = x[7], x[8], x[9]
    v1, v2, v3 = x[10], x[11], x[12]
    r1, r2, r3 = x[13], x[14], x[15]
    p1, p2, p3 = x[16], x[17], x[18]
    m_b = x[19]
    m1, m2, m3, J1, J2, J3, mbar, m0_fixed, g = (veh[0], veh[1], veh[2], veh[3], veh[4],
                                                  veh[5], veh[6], veh[7], veh[8])
    KD0, KD, KL0, KL, Kb, KM0, KM, KMY, KMR = (veh[9], veh[10], veh[11], veh[12], veh[13],
                                               veh[14], veh[15], veh[16], veh[17])
    Kq1, Kq2, Kq3 = veh[18], veh[19], veh[20]
    k1 = 2.0 * (q1 * q3 - q0 * q2)
    k2 = 2.0 * (q2 * q3 + q0 * q1)
    k3 = 1.0 - 2.0 * (q1 * q1 + q2 * q2)
    vxz2 = v1 * v1 + v3 * v3
    V2 = vxz2 + v2 * v2
    if V2 > 0.0:
        vxz = math.sqrt(vxz2)
        V = math.sqrt(V2)
        alpha = math.atan2(v3, v1)
        beta = math.atan2(v2, vxz)
        if vxz > 0.0:
            ca, sa = v1 / vxz, v3 / vxz
        else:
            ca, sa = 1.0, 0.0
        cb, sb = vxz / V, v2 / V
        D = (KD0 + KD * alpha * alpha) * V2
        L = (KL0 + KL * alpha) * V2
        SF = -Kb * beta * V2
        Fe1 = -D * ca * cb - SF * ca * sb + L * sa
        Fe2 = -D * sb + SF * cb
        Fe3 = -D * sa * cb - SF * sa * sb - L * ca
        Te1 = (KMR * beta + Kq1 * w1) * V2
        Te2 = (KM0 + KM * alpha + Kq2 * w2) * V2
        Te3 = (KMY * beta + Kq3 * w3) * V2
    else:
        Fe1 = Fe2 = Fe3 = Te1 = Te2 = Te3 = 0.0
    m0g = (m0_fixed + m_b) * g
    a1, a2, a3 = m1 * v1 + p1, m2 * v2 + p2, m3 * v3 + p3
    dv1 = (a2 * w3 - a3 * w2 + m0g * k1 + Fe1) / m1
    dv2 = (a3 * w1 - a1 * w3 + m0g * k2 + Fe2) / m2
    dv3 = (a1 * w2 - a2 * w1 + m0g * k3 + Fe3) / m3
    h1 = J1 * w1 + r2 * p3 - r3 * p2
    h2 = J2 * w2 + r3 * p1 - r1 * p3
    h3 = J3 * w3 + r1 * p2 - r2 * p1
    c1 = w2 * r3 - w3 * r2
    c2 = w3 * r1 - w1 * r3
    c3 = w1 * r2 - w2 * r1
    mg = mbar * g
    dw1 = (h2 * w3 - h3 * w2 + (m2 - m3) * v2 * v3 + c2 * p3 - c3 * p2
           + mg * (r2 * k3 - r3 * k2) + Te1) / J1
    dw2 = (h3 * w1 - h1 * w3 + (m3 - m1) * v3 * v1 + c3 * p1 - c1 * p3
           + mg * (r3 * k1 - r1 * k3) + Te2) / J2
    dw3 = (h1 * w2 - h2 * w1 + (m1 - m2) * v1 * v2 + c1 * p2 - c2 * p1
           + mg * (r1 * k2 - r2 * k1) + Te3) / J3
    d1 = p1 / mbar - v1 - c1
    d2 = p2 / mbar - v2 - c2
    d3 = p3 / mbar - v3 - c3
    zf[0] = -dv1 - (w2 * d3 - w3 * d2) - (dw2 * r3 - dw3 * r2)
    zf[1] = -dv2 - (w3 * d1 - w1 * d3) - (dw3 * r1 - dw1 * r3)
    zf[2] = -dv3 - (w1 * d2 - w2 * d1) - (dw1 * r2 - dw2 * r1)
    e1, e2, e3, i1, i2, i3 = veh[21], veh[22], veh[23], veh[24], veh[25], veh[26]
    zf[3] = e1 + r3 * r3 * i2 + r2 * r2 * i3  # eq. 3.22 (dynamics.mass_accel_gain3d)
    zf[4] = -r1 * r2 * i3
    zf[5] = -r1 * r3 * i2
    zf[6] = e2 + r3 * r3 * i1 + r1 * r1 * i3
    zf[7] = -r2 * r3 * i1
    zf[8] = e3 + r2 * r2 * i1 + r1 * r1 * i2


@numba.njit(**_JIT)
def fz_planar(x, veh, zf):
    """Z (zf[0], zf[1]) and F (zf[2] = F11, zf[3] = F13, zf[4] = F33) of the planar
    (r̈_P1, r̈_P3) = Z + F (u1, u3), thesis eqs. 3.29–3.30 (``control.closed_form_fz_planar``)."""
    theta, w2, v1, v3, r1, r3, p1, p3, m_b = (x[2], x[3], x[4], x[5], x[6], x[7], x[8],
                                              x[9], x[10])
    m1, m3, J2, mbar, m0_fixed, g = veh[0], veh[2], veh[4], veh[6], veh[7], veh[8]
    KD0, KD, KL0, KL, KM0, KM, Kq2 = veh[9], veh[10], veh[11], veh[12], veh[14], veh[15], veh[19]
    cth, sth = math.cos(theta), math.sin(theta)
    V2 = v1 * v1 + v3 * v3
    if V2 > 0.0:
        V = math.sqrt(V2)
        alpha = math.atan2(v3, v1)
        ca, sa = v1 / V, v3 / V
        D = (KD0 + KD * alpha * alpha) * V2
        L = (KL0 + KL * alpha) * V2
        M_DL = (KM0 + KM * alpha + Kq2 * w2) * V2
    else:
        ca, sa, D, L, M_DL = 1.0, 0.0, 0.0, 0.0, 0.0
    m0g = (m0_fixed + m_b) * g
    X1 = -m3 * v3 * w2 - p3 * w2 - m0g * sth + L * sa - D * ca
    X3 = m1 * v1 * w2 + p1 * w2 + m0g * cth - L * ca - D * sa
    Y = ((m3 - m1) * v1 * v3 - mbar * g * (r1 * cth + r3 * sth) + M_DL
         - w2 * (r1 * p1 + r3 * p3))
    rd1 = p1 / mbar - v1 - r3 * w2  # eq. 2.38
    rd3 = p3 / mbar - v3 + r1 * w2  # eq. 2.39
    zf[0] = -X1 / m1 - rd3 * w2 - r3 * Y / J2
    zf[1] = -X3 / m3 + rd1 * w2 + r1 * Y / J2
    e1, e3, i2 = veh[21], veh[23], veh[25]
    off = -r1 * r3 * i2  # eq. 3.29 (dynamics.mass_accel_gain_planar)
    zf[2] = e1 + r3 * r3 * i2
    zf[3] = off
    zf[4] = e3 + r1 * r1 * i2


@numba.njit("f8(f8)", **_JIT)
def wrap_angle(a):
    """Wrap to [-π, π) (``frames.wrap_angle``)."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi


@numba.njit("f8(f8, f8, f8)", **_JIT)
def _clip(v, lo, hi):
    return min(hi, max(lo, v))


@numba.njit(**_JIT)
def command(x, sp, planar, veh, ctl, zf, cmd):
    """The held command (``Controller.command``) into ``cmd`` = u1, u2, u3, u4, r_Pd (3),
    ω (3)."""
    if planar:
        psi = 0.0
    else:
        q0, q1, q2, q3 = x[3], x[4], x[5], x[6]
        psi = math.atan2(2.0 * (q0 * q3 + q1 * q2), 1.0 - 2.0 * (q2 * q2 + q3 * q3))
    r1d, r2d, r3d, m_bd = sp[SP_R1], sp[SP_R2], sp[SP_R3], sp[SP_MB]
    if sp[SP_HOLD] != 0.0 and not planar:  # eq. 4.8 (Controller._targets)
        s = -1.0 if sp[SP_XI] > 0.0 else 1.0
        lim = ctl[CTL_HEAD_MAX]
        r2d = min(lim, max(-lim, r2d + s * sp[SP_GAIN] * wrap_angle(sp[SP_PSI] - psi)))
    if ctl[CTL_LIMIT] != 0.0:
        r1d = _clip(r1d, -ctl[CTL_R1_MAX], ctl[CTL_R1_MAX])
        r2d = _clip(r2d, -ctl[CTL_R2_MAX], ctl[CTL_R2_MAX])
        m_bd = _clip(m_bd, ctl[CTL_MB_MIN], ctl[CTL_MB_MAX])
    mbar = veh[6]
    if planar:
        w2, v1, v3, r1, r3, p1, p3, m_b = x[3], x[4], x[5], x[6], x[7], x[8], x[9], x[10]
        d1 = p1 / mbar - v1 - r3 * w2  # eq. 2.38
        d3 = p3 / mbar - v3 + r1 * w2  # eq. 2.39
        o1 = -ctl[CTL_K_P1] * (r1 - r1d) - ctl[CTL_K_D1] * d1  # eq. 3.35
        o3 = -ctl[CTL_K_P3] * (r3 - r3d) - ctl[CTL_K_D3] * d3
        fz_planar(x, veh, zf)
        b1, b3 = o1 - zf[0], o3 - zf[1]
        a, b, c = zf[2], zf[3], zf[4]
        det = a * c - b * b  # eq. 3.27 (control._solve2)
        cmd[0] = (c * b1 - b * b3) / det
        cmd[1] = 0.0
        cmd[2] = (a * b3 - b * b1) / det
        r2d = 0.0
        o2 = 0.0
    else:
        w1, w2, w3, v1, v2, v3 = x[7], x[8], x[9], x[10], x[11], x[12]
        r1, r2, r3, p1, p2, p3, m_b = x[13], x[14], x[15], x[16], x[17], x[18], x[19]
        d1 = p1 / mbar - v1 - (w2 * r3 - w3 * r2)  # eq. 2.7
        d2 = p2 / mbar - v2 - (w3 * r1 - w1 * r3)
        d3 = p3 / mbar - v3 - (w1 * r2 - w2 * r1)
        o1 = -ctl[CTL_K_P1] * (r1 - r1d) - ctl[CTL_K_D1] * d1  # eq. 3.34
        o2 = -ctl[CTL_K_P2] * (r2 - r2d) - ctl[CTL_K_D2] * d2
        o3 = -ctl[CTL_K_P3] * (r3 - r3d) - ctl[CTL_K_D3] * d3
        fz3d(x, veh, zf)
        b1, b2, b3 = o1 - zf[0], o2 - zf[1], o3 - zf[2]
        a, bb, c, e, f, i = zf[3], zf[4], zf[5], zf[6], zf[7], zf[8]
        A = e * i - f * f  # eq. 3.18 by Cramer (control._solve3)
        B = c * f - bb * i
        C = bb * f - c * e
        det = a * A + bb * B + c * C
        E = a * i - c * c
        Fc = bb * c - a * f
        I_ = a * e - bb * bb
        cmd[0] = (A * b1 + B * b2 + C * b3) / det
        cmd[1] = (B * b1 + E * b2 + Fc * b3) / det
        cmd[2] = (C * b1 + Fc * b2 + I_ * b3) / det
    u4 = -ctl[CTL_K_PM] * (m_b - m_bd)  # eq. 3.33
    if ctl[CTL_LIMIT] != 0.0:
        u4 = _clip(u4, -ctl[CTL_PUMP_MAX], ctl[CTL_PUMP_MAX])
    cmd[3] = u4
    cmd[4], cmd[5], cmd[6] = r1d, r2d, r3d
    cmd[7], cmd[8], cmd[9] = o1, o2, o3


# ----------------------------------------------------------------------------- guidance


@numba.njit("void(f8[:, :], i8[:], f8, f8, f8, f8, f8, f8, f8, f8)", **_JIT)
def _emit(events, n_ev, k, kind, a, b, c, d, e, f):
    row = events[n_ev[0]]
    row[0], row[1], row[2], row[3], row[4], row[5], row[6], row[7] = k, kind, a, b, c, d, e, f
    n_ev[0] += 1


@numba.njit("void(f8[:], f8, f8[:, :], i8[:], f8)", **_JIT)
def _set_mode(gst, mode, events, n_ev, k):
    if mode != gst[S_MODE]:
        _emit(events, n_ev, k, EV_MODE, mode, gst[S_MODE], 0.0, 0.0, 0.0, 0.0)
        gst[S_MODE] = mode


@numba.njit("void(f8[:, :], f8, f8, b1, f8, f8[:])", **_JIT)
def _straight(table, mode, psi_d, hold, gain, sp):
    """``_GuidanceBase._straight`` into ``sp``."""
    row = table[1] if mode == UP or mode == SURFACE else table[0]
    sp[SP_MODE], sp[SP_XI], sp[SP_R1], sp[SP_R2], sp[SP_R3], sp[SP_MB] = (
        mode, row[0], row[1], row[2], row[3], row[4])
    sp[SP_PSI] = psi_d
    sp[SP_HOLD] = 1.0 if hold else 0.0
    sp[SP_GAIN] = gain if hold else 0.0


@numba.njit(**_JIT)
def _hold(gst, table, sp_mem, out):
    """``_GuidanceBase.hold_setpoint`` into ``out``."""
    if gst[S_HAS_SP] != 0.0:
        out[:] = sp_mem
    else:
        _straight(table, DOWN, 0.0, False, 0.0, out)
    out[SP_MODE] = HOLD
    out[SP_HOLD] = 0.0
    out[SP_GAIN] = 0.0


@numba.njit(**_JIT)
def _remember(gst, sp_mem, out):
    gst[S_HAS_SP] = 1.0
    out[:] = sp_mem


@numba.njit(**_JIT)
def crab_course(chi, speed, c_north, c_east):
    """(ψ, made good, cross, along) of ``current_guidance.crab_course``."""
    cs, sn = math.cos(chi), math.sin(chi)
    cross = -c_north * sn + c_east * cs
    along = c_north * cs + c_east * sn
    ratio = cross / speed
    if abs(ratio) >= 1.0:
        crab = -math.copysign(0.5 * math.pi, ratio)
        return chi + crab, along, cross, along
    crab = -math.asin(ratio)
    return chi + crab, math.sqrt(speed * speed - cross * cross) + along, cross, along


@numba.njit(**_JIT)
def _check_reachable(k, chi, dist, water, table, gst, sp_mem, events, n_ev):
    """``_GuidanceBase._check_reachable`` with a uniform estimate: False once the target
    is declared unreachable against the current (event, SURFACING, upward glide)."""
    if water[W_VALID] == 0.0 or gst[S_UNREACHABLE] != 0.0:
        return gst[S_UNREACHABLE] == 0.0
    sn = se = 0.0
    for _ in range(BAND_SAMPLES):  # current_guidance.band_mean_current
        sn += water[W_NORTH]
        se += water[W_EAST]
    cn, ce = sn / BAND_SAMPLES, se / BAND_SAMPLES
    u = water[W_SPEED]
    _, made_good, cross, along = crab_course(chi, u, cn, ce)
    if abs(cross) < u and made_good >= water[W_MIN_MADE_GOOD]:
        return True
    gst[S_UNREACHABLE] = 1.0
    _emit(events, n_ev, k, EV_UNREACHABLE, made_good, along, cross, u, dist, 0.0)
    gst[S_STATE] = SURFACING
    _set_mode(gst, SURFACE, events, n_ev, k)
    _straight(table, SURFACE, 0.0, False, 0.0, sp_mem)
    gst[S_HAS_SP] = 1.0
    return False


@numba.njit(**_JIT)
def guidance3d(k, t, x, gcf, table, target, water, gst, sp_mem, events, n_ev, out):
    """``Guidance3D.update`` (thesis eqs. 4.1, 4.6–4.8; crab angle in moving water): the
    set-point into ``out``."""
    st = gst[S_STATE]
    if not (st == TRANSIT or st == SURFACING):
        _hold(gst, table, sp_mem, out)
        return
    px, py, pz = x[0], x[1], x[2]
    xp, yp = target[0], target[1]
    dist = math.hypot(xp - px, yp - py)
    q0, q1, q2, q3 = x[3], x[4], x[5], x[6]
    psi = math.atan2(2.0 * (q0 * q3 + q1 * q2), 1.0 - 2.0 * (q2 * q2 + q3 * q3))
    chi = math.atan2(yp - py, xp - px)  # line of sight over ground
    psi_d = chi
    if water[W_VALID] != 0.0:  # Guidance3D.psi_d: the crab angle
        psi_d = crab_course(chi, water[W_SPEED], water[W_NORTH], water[W_EAST])[0]
    if st == TRANSIT:
        _check_reachable(k, chi, dist, water, table, gst, sp_mem, events, n_ev)
        st = gst[S_STATE]
    if st == SURFACING:
        if pz <= gcf[G_SURFACE]:
            _emit(events, n_ev, k, EV_SURFACED, px, py, pz, dist, 0.0, 0.0)
            gst[S_STATE] = COMPLETE
            _hold(gst, table, sp_mem, out)
            return
        out[:] = sp_mem
        return
    if (px - xp) ** 2 + (py - yp) ** 2 <= gcf[G_CYL_R] ** 2:  # eqs. 4.6/4.7
        _emit(events, n_ev, k, EV_CYLINDER, px, py, pz, dist, 0.0, 0.0)
        gst[S_STATE] = SURFACING
        _set_mode(gst, SPIRAL_UP, events, n_ev, k)
        row = table[2]
        sp_mem[SP_MODE], sp_mem[SP_XI], sp_mem[SP_R1], sp_mem[SP_R2], sp_mem[SP_R3] = (
            SPIRAL_UP, row[0], row[1], row[2], row[3])
        sp_mem[SP_MB], sp_mem[SP_PSI], sp_mem[SP_HOLD], sp_mem[SP_GAIN] = row[4], psi_d, 0.0, 0.0
        _remember(gst, sp_mem, out)
        return
    turning = gst[S_TURNING] != 0.0
    if turning:  # eq. 4.8 turn
        err = wrap_angle(psi_d - psi)
        rate = math.inf
        if gst[S_PREV_VALID] != 0.0 and t > gst[S_PREV_T]:
            rate = wrap_angle(psi - gst[S_PREV_PSI]) / (t - gst[S_PREV_T])
        gst[S_PREV_VALID], gst[S_PREV_T], gst[S_PREV_PSI] = 1.0, t, psi
        if abs(err) < gcf[G_TURN_TOL] and abs(rate) < gcf[G_TURN_RATE_TOL]:
            gst[S_TURNING] = 0.0
            turning = False
            _emit(events, n_ev, k, EV_TURN, math.degrees(err), math.degrees(rate), 0.0, 0.0,
                  0.0, 0.0)
    u0 = gst[S_U0]
    if pz > gcf[G_D_MAX]:  # eq. 4.1 inside 4.7, in every mode (the turn too)
        u = UP
        if u0 != u:
            _emit(events, n_ev, k, EV_BOUNDARY, 0.0, pz, 0.0, 0.0, 0.0, 0.0)
    elif pz < gcf[G_D_MIN] and u0 != DOWN:
        u = DOWN
        _emit(events, n_ev, k, EV_BOUNDARY, 1.0, pz, 0.0, 0.0, 0.0, 0.0)
    else:
        u = u0
    gst[S_U0] = u
    mode = TURN if turning and u == DOWN else u  # the turn: the down leg, heading held
    _set_mode(gst, mode, events, n_ev, k)
    _straight(table, u, psi_d, True, gcf[G_HEAD_GAIN], sp_mem)
    sp_mem[SP_MODE] = mode
    _remember(gst, sp_mem, out)


@numba.njit(**_JIT)
def guidance2d(k, t, x, gcf, table, target, water, gst, sp_mem, events, n_ev, out):
    """``Guidance2D.update`` (thesis eqs. 4.1–4.5): the set-point into ``out``."""
    st = gst[S_STATE]
    if not (st == TRANSIT or st == SURFACING):
        _hold(gst, table, sp_mem, out)
        return
    px, pz = x[0], x[1]
    xp, zp = target[0], target[2]
    rng = math.hypot(xp - px, zp - pz)
    if st == TRANSIT:
        passed = (xp - px) * gst[S_ALONG] <= 0.0
        closest = rng >= gst[S_PREV_RANGE] and gst[S_PREV_RANGE] <= gcf[G_REACH]
        if passed or closest:
            _emit(events, n_ev, k, EV_REACHED, rng, px, pz, 0.0 if passed else 1.0, 0.0, 0.0)
            gst[S_STATE] = SURFACING
            st = SURFACING
        gst[S_PREV_RANGE] = rng
    if st == TRANSIT:
        _check_reachable(k, 0.0 if gst[S_ALONG] > 0 else math.pi, rng, water, table, gst,
                         sp_mem, events, n_ev)
        st = gst[S_STATE]
    if st == SURFACING:
        if pz <= gcf[G_SURFACE]:
            _emit(events, n_ev, k, EV_SURFACED, px, pz, rng, 0.0, 0.0, 0.0)
            gst[S_STATE] = COMPLETE
            _hold(gst, table, sp_mem, out)
            return
        _set_mode(gst, SURFACE, events, n_ev, k)
        _straight(table, SURFACE, 0.0, False, 0.0, sp_mem)
        _remember(gst, sp_mem, out)
        return
    u0 = gst[S_U0]
    if pz > gcf[G_D_MAX]:  # eq. 4.1
        u = UP
        if u0 != u:
            _emit(events, n_ev, k, EV_BOUNDARY, 0.0, pz, 0.0, 0.0, 0.0, 0.0)
    elif pz < gcf[G_D_MIN]:
        u = DOWN
        if u0 != u:
            _emit(events, n_ev, k, EV_BOUNDARY, 1.0, pz, 0.0, 0.0, 0.0, 0.0)
    else:
        theta_los = math.atan2(pz - zp, (xp - px) * gst[S_ALONG])  # eq. 4.2
        v1, v2 = gcf[G_THETA_V1], gcf[G_THETA_V2]
        if water[W_VALID] != 0.0:  # the rays as glide paths over ground
            c_along = water[W_NORTH] * gst[S_ALONG]
            u_w = water[W_SPEED]
            v1 = math.atan2(u_w * math.tan(v1), u_w + c_along)  # ground_path_angle
            v2 = math.atan2(u_w * math.tan(v2), u_w + c_along)
        th1 = v1 - theta_los  # eq. 4.3
        th2 = v2 - theta_los  # eq. 4.4
        if th1 > 0.0 and th2 < 0.0:  # eq. 4.5
            u = u0
        elif abs(th1) < abs(th2):
            u = UP
        else:
            u = DOWN
    gst[S_U0] = u
    _set_mode(gst, u, events, n_ev, k)
    _straight(table, u, 0.0, False, 0.0, sp_mem)
    _remember(gst, sp_mem, out)


@numba.njit(**_JIT)
def guidance_schedule(k, t, steps_t, steps_sp, gcf, table, gst, sp_mem, events, n_ev, out):
    """``ScheduleGuidance.update``: set-point ``steps_sp[i]`` from ``steps_t[i]`` (s)."""
    if gst[S_STATE] != TRANSIT:
        _hold(gst, table, sp_mem, out)
        return
    if t >= gcf[G_T_END]:
        gst[S_STATE] = COMPLETE
        _emit(events, n_ev, k, EV_END, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
        _hold(gst, table, sp_mem, out)
        return
    i = int(gst[S_SCHED_I])
    while i + 1 < steps_t.shape[0] and steps_t[i + 1] <= t:
        i += 1
    if i != int(gst[S_SCHED_I]):
        gst[S_SCHED_I] = i
        sp = steps_sp[i]
        _emit(events, n_ev, k, EV_SWITCH, math.degrees(sp[SP_XI]), sp[SP_R1], sp[SP_R2],
              sp[SP_R3], sp[SP_MB], 0.0)
        _set_mode(gst, sp[SP_MODE], events, n_ev, k)
        sp_mem[:] = sp
        gst[S_HAS_SP] = 1.0
    out[:] = sp_mem


# ----------------------------------------------------------------------------- the loop


@numba.njit(**_JIT)
def run_loop(kind, planar, x0, t0, h, n_sub, g_every, n_max, veh, ctl, gcf, table, target,
             steps_t, steps_sp, water, gst, sp0, sp_mem, cn, ce,
             rec_t, rec_x, rec_cmd, rec_mode, rec_psi, events, n_ev):
    """``Mission.run`` after ``start``: step until COMPLETE or ``n_max`` periods
    (``planar``: X2 and the planar controller, else X3).

    Row i of the records holds the sample at t_i, the command held after it and the set-point
    in force (as ``MissionResult``); returns (rows, complete). ``sp0`` is the loop's initial
    set-point (``ClosedLoop.setpoint``), ``gst``/``sp_mem`` the guidance memory after
    ``set_target``; ``x0`` (advanced to the last state), ``gst`` and ``sp_mem`` are updated
    in place.
    """
    x = x0
    wk = np.empty((5, x.shape[0]))
    zf = np.empty(9)
    cmd = np.empty(10)
    sp = sp0.copy()
    complete = False
    rows = 0
    for k in range(n_max):
        t = t0 + k * h
        rec_t[k] = t
        rec_x[k, :] = x
        if k % g_every == 0:
            if kind == KIND_3D:
                guidance3d(k, t, x, gcf, table, target, water, gst, sp_mem, events, n_ev, sp)
            elif kind == KIND_2D:
                guidance2d(k, t, x, gcf, table, target, water, gst, sp_mem, events, n_ev, sp)
            else:
                guidance_schedule(k, t, steps_t, steps_sp, gcf, table, gst, sp_mem, events,
                                  n_ev, sp)
        command(x, sp, planar, veh, ctl, zf, cmd)
        if planar:
            step_planar(x, cmd[0], cmd[2], cmd[3], h, n_sub, veh, cn, wk)
        else:
            step3d(x, cmd[0], cmd[1], cmd[2], cmd[3], h, n_sub, veh, cn, ce, wk)
        rec_cmd[k, :] = cmd
        rec_mode[k] = int(sp[SP_MODE])
        rec_psi[k] = sp[SP_PSI]
        rows = k + 1
        if gst[S_STATE] == COMPLETE:
            complete = True
            break
    return rows, complete
