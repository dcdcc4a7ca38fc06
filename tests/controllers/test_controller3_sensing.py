"""Controller 3 under real sensing: the shipped robust/ex1_controller3_encoder config holds 300 s on the
benchmark's encoder cell (14-bit encoders, the 20 Hz estimator); the paper's law under it does not."""

import numpy as np

from fuzzy_mujoco.config.loader import load_config
from fuzzy_mujoco.io.resources import config_path
from fuzzy_mujoco.sim.engine import run
from fuzzy_mujoco.study.conditions import load_library

NAME = "robust/ex1_controller3_encoder.yaml"


def test_the_shipped_config_is_the_benchmark_encoder_cell():
    lib = load_library()
    cfg = load_config(config_path(NAME))
    cell = lib.condition("encoder14")["facts"]
    assert cfg["sensor"]["velocity"] == "difference" and cfg["sensor"]["velocity_cutoff"] == lib.cutoff_hz
    assert cfg["sensor"]["quantization"] == [2 * np.pi / 2 ** cell["encoder_bits"]] * 2
    assert cfg["controller"]["nussbaum"]["modification"] == "dead_zone" and cfg["sim"]["duration"] == 300.0


def test_it_holds_300_s_and_the_paper_law_does_not():
    res = run(load_config(config_path(NAME)))
    assert res.status == "completed", res.message
    assert max(res.metrics["rms_error_tail"]) <= 0.005  # measured ~2e-3 rad over the 5 benchmark seeds
    z = res.series["zeta"]
    assert np.max(np.abs(z)) < 3.0 and np.ptp(z[res.series["t"] >= 225.0]) < 0.05  # ζ bounded, not creeping
    paper = run(load_config(config_path(NAME), ["controller.nussbaum.modification=none"]))
    assert paper.status == "diverged" and paper.metrics["t_end"] < 300.0
