"""Which plants take unmodelled dynamics: the arm declares ``UNMODELLED`` and a payload on it is accepted;
the academic plant does not, and the same key is refused in one line naming the key and the plant."""

from __future__ import annotations

import pytest

from fuzzy_mujoco.config.loader import resolve_plan
from fuzzy_mujoco.errors import ConfigError


def test_a_payload_is_accepted_on_the_arm_and_refused_on_the_academic_plant():
    raw = {"controller": {"type": "pd"}, "sim": {"duration": 0.01}}
    plan = resolve_plan({**raw, "plant": {"type": "arm", "payload": {"mass": 0.5}}}, source="arm.yaml")
    assert plan.cfg["plant"]["payload"]["mass"] == 0.5
    with pytest.raises(ConfigError) as err:
        resolve_plan({**raw, "plant": {"type": "academic", "payload": {"mass": 0.5}}}, source="academic.yaml")
    e = err.value
    assert e.source == "academic.yaml" and e.key == "plant.payload.mass" and "academic" in e.message
