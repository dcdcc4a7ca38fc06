"""The divergence bound below 1 (sim.divergence_bound): the largest |x_j| is compared with it, nothing else.

check_state takes the largest |x_j| of the new state and stops the run when it leaves the bound, naming
that entry. A bound under 1 is a valid setting (a positive number): a run whose state stays inside it
completes, and one that leaves it names the entry that did, with its value beyond the bound.
"""

from __future__ import annotations

import numpy as np

from fuzzy_mujoco.config.loader import load_config
from fuzzy_mujoco.sim.engine import run


def _run(bound: float, duration: float):
    cfg = load_config(overrides=[f"sim.divergence_bound={bound}", f"sim.duration={duration}"])
    return run(cfg, engine="interpreted")


def test_a_state_inside_a_bound_under_1_completes():
    res = _run(0.5, 0.05)  # controller 1 on the arm from x0 = (0.25, 0, 0.25, 0): 50 steps near x0
    assert res.status == "completed", res.message
    assert np.max(np.abs(res.series["x"])) < 0.5


def test_a_state_leaving_a_bound_under_1_names_the_largest_entry():
    bound = 0.2  # below x0's 0.25: the first step's state leaves it
    res = _run(bound, 0.05)
    assert res.status == "diverged"
    head, _, rest = res.message.partition(" left the bound ")
    name, value = head.removeprefix("state ").split(" = ")
    assert name in ("q1", "qd1", "q2", "qd2") and rest.startswith("0.2 at t = 0.001 s")
    # the largest entry: q1 and q2 are still ~0.25 after one step of 1 ms, so the one named is at least that
    assert abs(float(value)) > 0.25 > bound
