"""Tail RMS error of computed torque on the nominal arm (no disturbance) at several steps.

Usage: ``PYTHONPATH=. python scripts/ct_floor.py``. Kp = 100, Kd = 20, y_d = sin t, x(0) of Example 1,
20 s, tail = last 25 %; the loop of ``tests/controllers/test_baselines_math.py`` with the compiled stage.
"""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from tests.controllers.test_baselines_math import _closed_loop, _ct_compiled

if __name__ == "__main__":
    print("| step | tail RMS e1 (rad) | tail RMS e2 (rad) |\n| --- | --- | --- |")
    for dt in (2e-3, 1e-3, 5e-4):
        rms, _, _ = _closed_loop(dt, _ct_compiled)
        print(f"| {dt * 1e3:g} ms | {rms[0]:.3e} | {rms[1]:.3e} |")
