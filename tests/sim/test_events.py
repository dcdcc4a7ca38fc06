"""An event at or after the end of the run is refused, naming its key (issue 20 item 7)."""

from __future__ import annotations

import numpy as np
import pytest

from fuzzy_mujoco.config.loader import load_config
from fuzzy_mujoco.errors import ConfigError
from fuzzy_mujoco.jit import interpreted
from fuzzy_mujoco.plants.unmodelled import event_schedule, model_from_config
from fuzzy_mujoco.sim import chain as C


@pytest.mark.parametrize("t", ["1.0", "0.9995", "5.0"])
def test_an_event_the_run_never_reaches_is_refused_at_load(t: str) -> None:
    with pytest.raises(ConfigError) as info:
        load_config(overrides=["sim.duration=1.0", f"events=[{{t: {t}, set: {{plant.payload.mass: 1.0}}}}]"], notices=[])
    msg = str(info.value)
    assert "events[0].t" in msg and "at most 0.999 s" in msg and "\n" not in msg


def test_the_last_step_and_the_first_still_take_an_event() -> None:
    cfg = load_config(overrides=["sim.duration=1.0", "events=[{t: 0.5, set: {plant.payload.mass: 1.0}}]"], notices=[])
    model = model_from_config(cfg["plant"], cfg["events"], cfg["sim"]["timestep"], cfg["sim"]["integrator"])
    ev = [{"t": 0.999, "set": {"plant.payload.mass": 1.0}}, {"t": 0.0, "set": {"plant.payload.mass": 2.0}}]
    steps = [e[0] for e in event_schedule(ev, model, 1e-3, duration=1.0)]
    assert sorted(set(steps)) == [0, 999]  # the run's steps are 0..999
    assert event_schedule(ev + [{"t": 7.0, "set": {}}], model, 1e-3) != []  # no duration: no end to check


def test_an_event_is_written_at_the_start_of_its_step_not_before_not_after() -> None:
    cfg = load_config(overrides=["sim.duration=1.0", "events=[{t: 0.5, set: {plant.payload.mass: 1.0}}]"], notices=[])
    model = model_from_config(cfg["plant"], cfg["events"], cfg["sim"]["timestep"], cfg["sim"]["integrator"])
    events = [{"t": t, "set": {"plant.payload.mass": m}} for t, m in ((0.15, 1.0), (0.1505, 2.0), (0.0, 3.0))]
    sched = event_schedule(events, model, 1e-3, duration=1.0)
    assert [(e[0], e[3]) for e in sched] == [(0, 3.0), (150, 1.0), (151, 2.0)]  # step ceil(t/h)
    steps = np.array([e[0] for e in sched], np.int64)
    values = np.array([e[3] for e in sched])
    view = np.zeros(1)
    ep = C.EventParams(steps, np.zeros(3, np.int64), np.zeros(3, np.int64), values, np.zeros(1, np.int64), (view,))
    seen = []
    for k in range(200):
        interpreted(C.apply_events)(ep, k)
        seen.append(view[0])  # what step k's controller and mj_step see
    want = np.where(np.arange(200) < 150, 3.0, np.where(np.arange(200) < 151, 1.0, 2.0))
    np.testing.assert_array_equal(seen, want)
