"""The layout of a robot's switching state (switching.py), shared with the lookahead design
that reads the other robots' phases."""

VR, LL = 0, 1
# a robot's l-l phase, floats: t_start, l_desired (2), P_x (2), theta_a, theta_b, T_r of
# the phase; then the lookahead's progress check in VR: the time and |z_e| of its last
# checkpoint
S_T0, S_LD0, S_LD1, S_TX, S_TY, S_THETA_A, S_THETA_B, S_TR, S_CHECK_T, S_CHECK_E = range(10)
SW_FLOATS = 10
# ints: case, design, target in area
S_CASE, S_DESIGN, S_IN_AREA = range(3)
SW_INTS = 3
