"""The numbers printed in the paper, each in one place, named after its symbol.

Boulkroune, Tadjine, M'Saad, Farza, "Fuzzy adaptive controller for MIMO nonlinear systems
with known and unknown control direction", Fuzzy Sets and Systems (2009), Section 5.
Config defaults (:mod:`fuzzy_mujoco.config.loader`) and the YAML files in ``configs/paper/`` are built
from these; the arm's physical parameters live in :class:`fuzzy_mujoco.plants.arm.ArmParams`.
"""

from __future__ import annotations

import math

# Section 5.1: "x(0) = [0.25 0 0.25 0], θ1(0) = 0 and θ2(0) = 0".
EX1_X0 = (0.25, 0.0, 0.25, 0.0)
# Section 5.2: "x(0) = [0.5 0 0.5 0]".
EX2_X0 = (0.5, 0.0, 0.5, 0.0)

# Sections 5.1 and 5.2: "y_d1 = sin(t) and y_d2 = sin(t)".
YD_AMPLITUDE = 1.0
YD_FREQUENCY = 1.0  # rad/s

# Sections 5.1 and 5.2: "square waves having an amplitude ±1 with a period of 2π (s)".
DISTURBANCE_AMPLITUDE = 1.0
DISTURBANCE_PERIOD = 2.0 * math.pi  # s

# Section 5.1(a), controller 1 (eq. 39 with the PI law).
EX1_C1_GAMMA0 = 500.0  # γ01 = γ02
EX1_C1_GAMMA1 = 500.0  # γ11 = γ12
EX1_C1_SIGMA = 0.005  # σ1 = σ2 (printed "0, 005")
EX1_C1_LAMBDA = 2.0  # λ1 = λ2, eq. 5
EX1_C1_K1 = 0.2  # k1i, eq. 39
EX1_C1_K0 = 0.2  # k0i, eq. 39

# Section 5.1(b), controller 2 (eq. 63): printed the same as controller 1.
EX1_C2_GAMMA0 = 500.0
EX1_C2_GAMMA1 = 500.0
EX1_C2_SIGMA = 0.005
EX1_C2_LAMBDA = 2.0
EX1_C2_K1 = 0.2
EX1_C2_K0 = 0.2

# Section 5.1(c), controller 3 (eq. 67-69).
EX1_C3_GAMMA0 = 200.0
EX1_C3_GAMMA1 = 200.0
EX1_C3_SIGMA = 0.1
EX1_C3_LAMBDA = 2.0
EX1_C3_K1 = 0.1
EX1_C3_K0 = 0.1

# Section 5.1(a)-(c): "three triangular membership functions uniformly distributed on the
# interval [-2, 2]" for q1, q̇1, q2, q̇2, "and [-25, 25] for u2".
STATE_UNIVERSE = (-2.0, 2.0)
U_UNIVERSE = (-25.0, 25.0)
N_SETS = 3

# Section 5.2 prints only γ0 and γ1 legibly (the other lists are garbled): 200 for controllers 1 and 2,
# 100 for controller 3; they live in configs/paper/ex2_controller*.yaml, their only users.

# Section 5: simulated horizon of Figs. 2-7.
DURATION = 20.0  # s
