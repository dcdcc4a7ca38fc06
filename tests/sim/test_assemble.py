"""The assembled chain's buffers and their named views (fuzzy_mujoco.sim.assemble): the views are the
rows the loop wrote, under their series names, and the engine's uninitialised buffers change nothing."""

from __future__ import annotations

import math

import numpy as np
import pytest

import fuzzy_mujoco as fm
from fuzzy_mujoco.sim import assemble as A
from fuzzy_mujoco.sim import chain as C
from fuzzy_mujoco.sim import engine


class _Asm:
    def __init__(self, diagnostics, use_limit):
        self.diagnostics, self.views = diagnostics, A.view_plan(diagnostics, use_limit)


def _reference_views(buf, n, diagnostics, use_limit):
    """The views as the engine defined them before the plan: every field, u_cmd with a limit, diag split."""
    out = {k: getattr(buf, k)[:n] for k in buf._fields if k not in ("u_cmd", "diag")}
    if use_limit:
        out["u_cmd"] = buf.u_cmd[:n]
    j = 0
    for name, shape in diagnostics:
        w = math.prod(shape)
        out[name] = buf.diag[:n, j : j + w].reshape((n,) + tuple(shape))
        j += w
    return out


@pytest.mark.parametrize("use_limit", [False, True])
def test_chunk_views_name_the_rows_as_before(use_limit):
    diagnostics = (("theta_norm", (2,)), ("zeta", ()), ("block", (2, 3)), ("e_sensed", (2,)))
    rng = np.random.default_rng(0)
    n_rec = 2 + 1 + 6 + 2
    buf = A.chunk_buffers(16, 4, 2, use_limit, n_rec, np.empty)
    for a in buf:
        a[...] = rng.normal(size=a.shape)
    for n in (0, 5, 16):
        got = A.chunk_views(buf, n, _Asm(diagnostics, use_limit))
        want = _reference_views(buf, n, diagnostics, use_limit)
        assert list(got) == list(want)  # the order too: the spool lays the .npz out in it
        for k in want:
            owner = buf.diag if k in dict(diagnostics) else getattr(buf, k)
            assert got[k].shape == want[k].shape and (n == 0 or np.shares_memory(got[k], owner)), k  # views
            np.testing.assert_array_equal(got[k], want[k])


def test_the_view_plan_follows_its_arguments_also_when_kept():
    d1, d2 = (("a", (2,)),), (("a", (2,)), ("b", ()))
    p1, p2 = A.view_plan(d1, False), A.view_plan(d2, False)
    assert [x[0] for x in p2.diag] == ["a", "b"] and [x[0] for x in p1.diag] == ["a"]
    assert "u_cmd" in dict(A.view_plan(d1, True).fields) and "u_cmd" not in dict(p1.fields)
    assert A.view_plan((("a", [3]),), False).diag == (("a", 0, 3, None),)  # a plugin's list: not kept, same plan
    assert A.view_plan((("a", (3,)),), False).diag == (("a", 0, 3, None),)
    assert A.view_plan((("a", (1, 3)),), False).diag == (("a", 0, 3, (1, 3)),)


_REAL_BUFFERS = A.chunk_buffers


def _filled_buffers(monkeypatch, fill):
    real = _REAL_BUFFERS

    def filled(chunk, nx, p, use_limit, n_rec, new):
        assert new is np.empty  # the engine asks for uninitialised buffers
        return real(chunk, nx, p, use_limit, n_rec, lambda shape: np.full(shape, fill))

    monkeypatch.setattr(A, "chunk_buffers", filled)


CASES = {
    "c3 (diagnostics)": ("paper/ex1_controller3", ["sim.duration=0.3"]),
    "torque limit, every 3rd row": (
        "paper/ex1_controller1",
        ["sim.duration=0.3", "sim.torque_limit=[3.0, 3.0]", "output.timeseries=every:3"],
    ),
    "diverged mid-chunk": ("paper/ex1_controller1", ["sim.duration=1", "sim.divergence_bound=0.5"]),
}


@pytest.mark.parametrize("name", sorted(CASES))
def test_rows_the_loop_did_not_write_are_never_read(name, monkeypatch):
    base, overrides = CASES[name]
    cfg = fm.load_config(base, overrides)
    _filled_buffers(monkeypatch, 0.0)  # as np.zeros made them before
    clean = engine.run(cfg, chunk=64)  # several chunks, the last one part-filled
    _filled_buffers(monkeypatch, np.nan)  # every row the loop does not write is NaN
    dirty = engine.run(cfg, chunk=64)
    assert dirty.status == clean.status and dirty.message == clean.message
    drop = ("wall_time_s",)
    assert {k: v for k, v in dirty.metrics.items() if k not in drop} == {
        k: v for k, v in clean.metrics.items() if k not in drop
    }
    assert sorted(dirty.series) == sorted(clean.series)
    for k in clean.series:
        np.testing.assert_array_equal(np.asarray(dirty.series[k]), np.asarray(clean.series[k]), err_msg=k)


def test_the_env_keeps_zeroed_buffers():
    buf = A.chunk_buffers(3, 2, 1, False, 0, np.zeros)
    assert all(not a.any() for a in buf) and buf.u_cmd.shape == (1, 1) and isinstance(buf, C.Buffers)


def test_the_bounds_checked_twin_is_kept_per_stage_object():
    from numba import njit

    from fuzzy_mujoco.sim.plugin_check import bounds_checked

    @njit
    def third_party_stage(x):  # this test module is not the package's: a third party's stage
        x[0] = 1.0

    twin = A._bounds_checked(third_party_stage)
    assert twin is not third_party_stage and twin is bounds_checked(third_party_stage)
    assert A._bounds_checked(third_party_stage) is twin
    assert A._bounds_checked(C.clip_actuator) is C.clip_actuator  # a built-in stage runs as it is
    for _ in range(300):  # stage objects made per run: the memo stays bounded
        A._bounds_checked(object())
    assert len(A._CHECKED) <= 256
