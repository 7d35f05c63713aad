"""The study's numbers, each written once (Eisaki et al., Table 1 and Secs. 2-3).

Every module that needs one of them imports it from here; a literal elsewhere is a
second home for the same fact.
"""

from __future__ import annotations

import math

__all__ = [
    "FRAME_RATE_HZ",
    "FRAME_DT_S",
    "SIM_DT_S",
    "FLIGHT_DURATION_S",
    "ALPHA_STALL_RAD",
    "TABLE1_V0_MPS",
    "TABLE1_WING_AREA_M2",
    "TABLE1_MASS_KG",
    "TABLE1_RHO_KGPM3",
    "TABLE1_G_MPS2",
    "PAPER_FIT",
    "EPISODE_TIME_LIMIT_S",
]

#: Camera frame rate [frames/s] of the field recordings (Sec. 2.1).
FRAME_RATE_HZ = 59.94
#: One video frame [s].
FRAME_DT_S = 1.0 / FRAME_RATE_HZ
#: RK4 step of the paper's simulation [s] (Sec. 3.2).
SIM_DT_S = 0.00015
#: Span of flight analysed before the landing [s] (Sec. 3.2).
FLIGHT_DURATION_S = 1.5
#: Stall angle of the paper's coefficient model [rad] (Fig. 5, our reading): pi/8.
ALPHA_STALL_RAD = math.pi / 8

#: Table 1: initial velocity (v_x', v_z) [m/s].
TABLE1_V0_MPS = (5.3, -0.2)
#: Table 1: wing area S [m^2] (Larus canus).
TABLE1_WING_AREA_M2 = 0.115
#: Table 1: mass M [kg].
TABLE1_MASS_KG = 0.370
#: Table 1: air density rho [kg/m^3]. The table prints "g/m^3", a typo: with g/m^3 the
#: lift would be about 1000 times too small to carry the bird.
TABLE1_RHO_KGPM3 = 1.205
#: Table 1: gravity g [m/s^2].
TABLE1_G_MPS2 = 9.806

#: The paper's best fit (C_l_max, C_d_max) on the 0.25 grid (Sec. 3.2).
PAPER_FIT = (2.25, 1.25)

#: Time limit of a GullLanding episode [s]: twice the analysed span (ours, not the paper's).
EPISODE_TIME_LIMIT_S = 3.0
