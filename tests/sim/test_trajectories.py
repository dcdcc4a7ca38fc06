"""The reference stage: each type's derivatives are consistent; the file reader is strict."""

import math

import numpy as np
import pytest

from fuzzy_mujoco.errors import ConfigError
from fuzzy_mujoco.sim.reference_build import make_reference
from fuzzy_mujoco.sim.reference_file import smoothing_spline
from fuzzy_mujoco.sim.references import sinusoid_derivatives
from fuzzy_mujoco.sim.trajectories import reference_eval

R = 3  # check one order beyond what the controllers use


def _eval(params, t, interpreted=False):
    out = np.empty((R + 1, params.offset.shape[0] if params.offset.size else params.table.shape[0]))
    (reference_eval.py_func if interpreted else reference_eval)(params, float(t), out)
    return out


def _check_fd(params, times, h, tol, orders=R):
    """Central differences of row m match row m + 1 to O(h²)."""
    for t in times:
        lo, mid, hi = _eval(params, t - h), _eval(params, t), _eval(params, t + h)
        for m in range(orders):
            fd = (hi[m] - lo[m]) / (2 * h)
            assert np.allclose(fd, mid[m + 1], rtol=0, atol=tol), (t, m, fd, mid[m + 1])


def test_sinusoid_matches_the_existing_closed_form():
    cfg = {"type": "sinusoid", "amplitude": [1.0, 0.5], "frequency": [1.0, 2.0], "phase": [0.0, 0.3],
           "offset": [0.0, 0.1]}
    p = make_reference(cfg, 2)
    for t in (0.0, 0.7, 13.2):
        want = sinusoid_derivatives(t, R, *(np.array(cfg[k]) for k in ("amplitude", "frequency", "phase", "offset")))
        assert np.allclose(_eval(p, t), want, rtol=1e-14, atol=1e-15)
        assert np.array_equal(_eval(p, t), _eval(p, t, interpreted=True))


def test_multisine_derivatives_are_consistent():
    cfg = {"type": "multisine", "offset": [0.2, -0.1],
           "terms": [{"amplitude": 0.5, "frequency": 1.0}, {"amplitude": [0.2, 0.3], "frequency": 3.0, "phase": 1.0}]}
    p = make_reference(cfg, 2)
    out = _eval(p, 0.0)
    assert np.allclose(out[0], [0.2 + 0.2 * math.sin(1.0), -0.1 + 0.3 * math.sin(1.0)])
    _check_fd(p, np.linspace(0.1, 10, 17), 1e-4, 1e-6)


def test_filtered_step_final_value_zero_initial_derivatives_and_continuity():
    a = 8.0
    cfg = {"type": "step", "initial": [0.0, 1.0], "steps": [{"t": 1.0, "value": [1.0, -1.0]},
                                                        {"t": 4.0, "value": [0.5, 0.0]}],
           "filter_order": 3, "bandwidth": a}
    p = make_reference(cfg, 2)
    assert np.array_equal(_eval(p, 0.99), [[0.0, 1.0], [0, 0], [0, 0], [0, 0]])
    at = _eval(p, 1.0)
    assert np.allclose(at[:3], [[0.0, 1.0], [0, 0], [0, 0]], atol=1e-15)  # y, ẏ, ÿ continuous at t_j
    assert np.allclose(_eval(p, 3.99)[0], [1.0, -1.0], atol=1e-8)
    assert np.allclose(_eval(p, 30.0), [[0.5, 0.0], [0, 0], [0, 0], [0, 0]], atol=1e-12)
    # closed form of order 3: ÿ = a³ e^{−aτ} (τ − a τ²/2) per unit height
    for tau in (0.05, 0.2, 0.7):
        want = a**3 * math.exp(-a * tau) * (tau - a * tau**2 / 2)
        assert math.isclose(_eval(p, 1.0 + tau)[2, 0], want, rel_tol=1e-12, abs_tol=1e-12)
    _check_fd(p, [1.03, 1.3, 2.5, 4.2], 1e-5, 1e-4, orders=2)
    assert np.array_equal(_eval(p, 1.3), _eval(p, 1.3, interpreted=True))


def _write(tmp_path, text, name="ref.csv"):
    f = tmp_path / name
    f.write_text(text)
    return f


def test_file_spline_interpolates_and_differentiates(tmp_path):
    t = np.linspace(0, 10, 501)
    rows = "\n".join(f"{a!r},{math.sin(a)!r},{math.cos(2 * a)!r}" for a in t.tolist())
    _write(tmp_path, "# samples of sin t and cos 2t\nt, yd1, yd2\n" + rows + "\n")
    p = make_reference({"type": "file", "file": "ref.csv"}, 2, duration=10.0, base_dir=tmp_path)
    assert np.allclose(p.table[0, 0], np.sin(t), atol=1e-15)  # α = 0 interpolates
    for s in (1.234, 5.01, 8.7):
        out = _eval(p, s)
        assert np.allclose(out[:3, 0], [math.sin(s), math.cos(s), -math.sin(s)], atol=[1e-7, 1e-5, 2e-3])
        assert np.array_equal(out, _eval(p, s, interpreted=True))
    _check_fd(p, [1.2345, 4.321, 7.77], 1e-6, 1e-5, orders=2)
    assert abs(_eval(p, 0.0)[1, 0] - 1.0) < 1e-4  # the first and last samples belong to the table
    # natural end conditions force ÿ = 0 at the ends: sin has ÿ(10) ≠ 0, so the end slope is only O(h)
    assert abs(_eval(p, 10.0)[1, 0] - math.cos(10.0)) < 1e-2


def test_smoothing_spline_limits():
    rng = np.random.default_rng(3)
    t = np.linspace(0, 1, 200)
    line = 2.0 * t - 1.0
    g, gam = smoothing_spline(t, line, 1.0)  # a line costs no curvature: reproduced for any α
    assert np.allclose(g, line, atol=1e-12) and np.allclose(gam, 0, atol=1e-9)
    y = np.sin(6 * t) + 0.05 * rng.normal(size=t.size)
    g_small, _ = smoothing_spline(t, y, 1e-7)
    assert np.sqrt(np.mean((g_small - np.sin(6 * t)) ** 2)) < 0.05 * 0.7  # noise reduced
    g_big, _ = smoothing_spline(t, y, 1e9)  # α → ∞: the least-squares line
    assert np.allclose(g_big, np.polyval(np.polyfit(t, y, 1), t), atol=1e-5)


def test_file_with_derivative_columns_uses_them(tmp_path):
    t = np.linspace(0, 6, 61)
    rows = "\n".join(f"{a!r},{math.sin(a)!r},{a * a!r},{math.cos(a)!r},{2 * a!r},{-math.sin(a)!r},2.0" for a in t.tolist())
    _write(tmp_path, "t,yd1,yd2,yd1_dot,yd2_dot,yd1_ddot,yd2_ddot\n" + rows)
    p = make_reference({"type": "file", "file": "ref.csv"}, 2, base_dir=tmp_path)
    assert np.allclose(_eval(p, 0.1 * 17)[:3, 0], [math.sin(1.7), math.cos(1.7), -math.sin(1.7)], atol=1e-14)
    s = 2.345  # between samples: a quintic reproduces t² exactly and sin t to O(h⁶)
    assert np.allclose(_eval(p, s)[:3, 1], [s * s, 2 * s, 2.0], atol=1e-12)
    assert np.allclose(_eval(p, s)[:3, 0], [math.sin(s), math.cos(s), -math.sin(s)], atol=[1e-9, 1e-7, 1e-5])
    _check_fd(p, [0.55, 3.01, 5.5], 1e-5, 1e-6, orders=2)
    assert np.array_equal(_eval(p, 7.0)[1:], np.zeros((R, 2)))  # held after the end


@pytest.mark.parametrize("text,where,what", [
    ("t,y1,y2\n0,0,0\n", ":1:", "expected the header"),
    ("t,yd1,yd2\n0,0,0\n1,0\n", ":3:", "expected 3 comma-separated"),
    ("t,yd1,yd2\n0,0,0\n1,x,0\n", ":3:", "expected numbers"),
    ("t,yd1,yd2\n0,0,0\n1,nan,0\n", ":3:", "finite"),
    ("t,yd1,yd2\n0,0,0\n1,0,0\n1,0,0\n", ":4:", "strictly increasing"),
    ("t,yd1,yd2\n0,0,0\n1,0,0\n", "ref.csv", "at least 4 rows"),
])
def test_bad_file_is_one_line_naming_file_and_line(tmp_path, text, where, what):
    _write(tmp_path, text)
    with pytest.raises(ConfigError, match=what) as exc:
        make_reference({"type": "file", "file": "ref.csv"}, 2, base_dir=tmp_path)
    msg = str(exc.value)
    assert "\n" not in msg and where in msg and "reference.file" in msg


def test_file_must_exist_be_regular_and_cover_the_run(tmp_path):
    with pytest.raises(ConfigError, match="cannot read"):
        make_reference({"type": "file", "file": "missing.csv"}, 2, base_dir=tmp_path)
    (tmp_path / "dir.csv").mkdir()
    with pytest.raises(ConfigError, match="regular file"):
        make_reference({"type": "file", "file": "dir.csv"}, 2, base_dir=tmp_path)
    _write(tmp_path, "t,yd1,yd2\n" + "\n".join(f"{k},0,0" for k in range(5)))
    with pytest.raises(ConfigError, match="covering"):
        make_reference({"type": "file", "file": "ref.csv"}, 2, duration=20.0, base_dir=tmp_path)


@pytest.mark.parametrize("cfg,key", [
    ({"type": "ramp"}, "reference.type"),
    ({"type": "step", "steps": [{"t": 1, "value": 1}], "filter_order": 2}, "reference.filter_order"),
    ({"type": "step", "steps": [{"t": 2, "value": 1}, {"t": 1, "value": 0}]}, "reference.steps"),
    ({"type": "step", "steps": [{"t": 1, "value": 1}], "bandwidth": 0}, "reference.bandwidth"),
    ({"type": "multisine", "terms": []}, "reference.terms"),
    ({"type": "multisine", "terms": [{"amplitude": [1, 2, 3]}]}, r"reference.terms\[0\].amplitude"),
    ({"type": "file", "file": "x.csv", "smoothing": -1}, "reference.smoothing"),
])
def test_bad_reference_config_names_the_key(cfg, key):
    with pytest.raises(ConfigError, match=key):
        make_reference(cfg, 2)
