"""A fuzzy controller's own ``controller.fuzzy`` and ``controller.nussbaum`` sections reach what it builds.

- ``controller.fuzzy.universe`` (every input's universe) and ``controller.fuzzy.universes.NAME`` (one
  input's) are in the resolved config, and each fuzzy system has prod(n_sets) rules over its inputs;
- each of the three ``controller.nussbaum.modification`` names builds the code that zeta_rate reads
  (ZMOD_NONE, ZMOD_DEAD_ZONE, ZMOD_LEAKAGE), with its δ and σ_ζ.
"""

from __future__ import annotations

import math

import pytest

from fuzzy_mujoco.config.loader import load_config
from fuzzy_mujoco.controllers import nussbaum as NB
from fuzzy_mujoco.sim.experiment import Experiment


def _experiment(*overrides: str) -> tuple[dict, Experiment]:
    cfg = load_config(overrides=["sim.duration=0.01", *overrides])
    return cfg, Experiment.from_config(cfg)


@pytest.mark.parametrize("ctrl", ["direct", "indirect", "nussbaum"])
def test_the_fuzzy_section_s_universes_are_resolved_and_built(ctrl):
    cfg, exp = _experiment(
        f"controller.type={ctrl}",
        "controller.fuzzy.universe.n_sets=3",
        "controller.fuzzy.universe.hi=1.5",
        "controller.fuzzy.universes.qd2.n_sets=2",
    )
    fz = cfg["controller"]["fuzzy"]
    assert fz["universe"]["n_sets"] == 3 and fz["universe"]["hi"] == 1.5
    for name in ("q1", "qd1", "q2"):
        assert fz["universes"][name] == {"lo": -2.0, "hi": 1.5, "n_sets": 3, "kind": "triangular"}
    assert fz["universes"]["qd2"]["n_sets"] == 2
    c = exp.controller
    for z, basis in zip(fz["inputs"], c.bases):
        ns = [fz["universes"][n]["n_sets"] for n in z]
        assert basis.n_rules == math.prod(ns)
        assert [u.n_sets for u in basis.universes] == ns
        assert all(u.hi == fz["universes"][n]["hi"] for u, n in zip(basis.universes, z))


@pytest.mark.parametrize(
    "name, code", [("none", NB.ZMOD_NONE), ("dead_zone", NB.ZMOD_DEAD_ZONE), ("leakage", NB.ZMOD_LEAKAGE)]
)
def test_each_zeta_modification_name_builds_its_code(name, code):
    _, exp = _experiment(
        "controller.type=nussbaum",
        f"controller.nussbaum.modification={name}",
        "controller.nussbaum.dead_zone_width=0.03",
        "controller.nussbaum.leakage_rate=0.5",
    )
    cp = exp.controller.build().params
    assert cp.zeta_mod == code
    assert (cp.dz_width, cp.leak) == (0.03, 0.5)
    assert NB.ZETA_MODIFICATIONS[code] == name
