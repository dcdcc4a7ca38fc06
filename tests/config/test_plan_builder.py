"""The plan builder's per-process memos (config/plan_builder.py): keyed by all they read, copies handed out."""

from __future__ import annotations

import numpy as np
import pytest

from fuzzy_mujoco.config import plan_builder
from fuzzy_mujoco.paper.filtered_error import tracker_params


def _same(a, b) -> bool:
    return all(
        (x.dtype == y.dtype and x.shape == y.shape and x.tobytes() == y.tobytes())
        if isinstance(x, np.ndarray)
        else (type(x) is type(y) and x == y)
        for x, y in zip(a, b, strict=True)
    )


CASES = [
    (np.array([2.0, 2.0]), (2, 2), 4),
    (np.array([2.0, 3.0]), (2, 2), 4),  # another λ
    (np.array([2.0, 2.0]), (2, 1), 3),  # other degrees and state size
    (np.array([2.0, 2.0]), (2, 2), 5),  # only the state size
    (np.array([-0.0, 2.0]), (2, 2), 4),  # -0.0 is not 0.0 (λ is taken bit for bit)
    (np.array([0.0, 2.0]), (2, 2), 4),
    (np.array([2.0]), (3,), 3),
]


def test_tracker_of_is_tracker_params_for_every_field_of_its_key():
    plan_builder._TRACKERS.clear()
    for _ in range(2):  # built, then from the memo
        for lam, degrees, nx in CASES:
            got = plan_builder.tracker_of(lam, degrees, nx)
            assert _same(got, tracker_params(lam, degrees, nx)), (lam, degrees, nx)
    assert len(plan_builder._TRACKERS) == len(CASES)


def test_tracker_of_hands_out_its_own_arrays():
    plan_builder._TRACKERS.clear()
    lam = np.array([2.0, 2.0])
    a = plan_builder.tracker_of(lam, (2, 2), 4)
    a.C[:] = 99.0
    a.deg[:] = 7
    b = plan_builder.tracker_of(lam, (2, 2), 4)
    assert _same(b, tracker_params(lam, (2, 2), 4))
    assert all(x is not y for x, y in zip(a, b) if isinstance(x, np.ndarray))


@pytest.mark.parametrize("memo", [True, False])
def test_resolve_controller_hands_out_its_own_copy_and_keys_on_the_exact_section(memo, monkeypatch):
    from fuzzy_mujoco.config import section_memo
    from fuzzy_mujoco.config.loader import resolve_plan

    monkeypatch.setattr(section_memo, "ENABLED", memo)  # the section handed over: the memo's own, or a walk's
    plan_builder._CONTROLLERS.clear()
    a = resolve_plan({"controller": {"k0": 0.2}}).cfg["controller"]
    b = resolve_plan({"controller": {"k0": 0.2}}).cfg["controller"]
    c = resolve_plan({"controller": {"k0": 0.3}}).cfg["controller"]
    assert a == b and a is not b and c["k0"] == [0.3, 0.3] and a["k0"] == [0.2, 0.2]
    b["fuzzy"]["universes"]["q1"]["lo"] = -9.0
    assert resolve_plan({"controller": {"k0": 0.2}}).cfg["controller"] == a
    assert len(plan_builder._CONTROLLERS) == 2
