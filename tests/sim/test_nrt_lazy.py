"""A cached run loads its kernels without initialising numba's runtime (NRT) when their code never calls
it, and still initialises it for cached code that does (fuzzy_mujoco.sim.kernel_load.load_entry)."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap

MODULE = """
import numpy as np
from numba import njit

@njit(cache=True)
def allocates(n):
    return np.zeros(n).sum() + n  # np.zeros: reference-counted memory, NRT calls

@njit(cache=True, _nrt=False)
def plain(x):
    return x + 1.0
"""

CHECK = """
import sys
import fuzzy_mujoco.sim.kernel_load  # installs the cache loader
from numba.core.runtime import rtsys
import nrtmod
assert nrtmod.plain(1.0) == 2.0
assert nrtmod.plain.stats.cache_hits, "plain was not loaded from the cache"
print("after plain", rtsys._init)
assert nrtmod.allocates(3) == 3.0
assert nrtmod.allocates.stats.cache_hits, "allocates was not loaded from the cache"
print("after allocates", rtsys._init)
"""


def test_nrt_initialised_only_for_cached_code_that_calls_it(tmp_path):
    (tmp_path / "nrtmod.py").write_text(textwrap.dedent(MODULE))
    env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp_path / "cache"), "PYTHONPATH": str(tmp_path)}
    warm = "import nrtmod; nrtmod.plain(1.0); nrtmod.allocates(3)"
    subprocess.run([sys.executable, "-c", warm], env=env, check=True, cwd=tmp_path, timeout=120)
    res = subprocess.run(
        [sys.executable, "-c", CHECK], env=env, capture_output=True, text=True, cwd=tmp_path, timeout=120
    )
    assert res.returncode == 0, res.stderr
    assert res.stdout.split("\n")[:2] == ["after plain False", "after allocates True"]
