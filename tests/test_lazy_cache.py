"""numba's disk cache of the package's functions is set up on first use, not at import
(fuzzy_mujoco.jit._LazySourceKeyedCache), and then behaves as the eager one."""

from __future__ import annotations

import subprocess
import sys

CHECK = """
import fuzzy_mujoco.sim.chain as C
from fuzzy_mujoco import jit
c = C.clip_actuator._cache
assert isinstance(c, jit.SourceKeyedCache)
assert "_impl" not in c.__dict__ and "_fm_py_func" in c.__dict__, "set up at import"
path = c._cache_path  # first use: numba's set-up now
assert "_impl" in c.__dict__ and "_fm_py_func" not in c.__dict__
eager = jit.SourceKeyedCache(C.clip_actuator.py_func, c.packages)
assert path == eager._cache_path and c._impl.locator.get_source_stamp() == eager._impl.locator.get_source_stamp()
assert c._cache_file._index_path == eager._cache_file._index_path
print("ok")
"""


def test_cache_set_up_on_first_use_like_the_eager_one():
    res = subprocess.run([sys.executable, "-c", CHECK], capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr
    assert res.stdout.strip() == "ok"
