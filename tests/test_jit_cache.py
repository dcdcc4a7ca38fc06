"""The compiled disk cache is keyed by every source it draws from (fuzzy_mujoco/jit.py, issue 20 item 1).

A throwaway plugin package in tmp_path: a ``@helper`` and a constant in one module, a ``@stage`` calling
them in another, and a loop (``kernel(fn, draws_from=...)``) in a second package that takes the stage as
an argument, like :func:`fuzzy_mujoco.sim.chain.compiled_loop`. Each run is a fresh process sharing one
fresh NUMBA_CACHE_DIR, as a user's successive runs are.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from fuzzy_mujoco import jit
from fuzzy_mujoco.sim import chain as C

HELPERS = """
from fuzzy_mujoco.jit import helper

SCALE = 2.0


@helper
def scale(x):
    return SCALE * x
"""

STAGES = """
from fuzzy_mujoco.jit import stage
from tplug.helpers import scale


@stage
def torque(x):
    return scale(x) + 1.0
"""

LOOP = """
from fuzzy_mujoco.jit import kernel


def _loop(f, x):
    return f(x) + f(2.0 * x)


def make(stage_fn):
    return kernel(_loop, draws_from=(stage_fn,))
"""

MAIN = """
import json, sys
from fuzzy_mujoco.jit import stabilise
from tplug.stages import torque
from tloop.loop import make

loop = make(stabilise(torque))
out = {"stage": torque(3.0), "loop": loop(torque, 3.0)}
d = {"stage": getattr(torque, "python_twin", torque), "loop": loop}  # a call from Python runs the twin
out["hits"] = {k: sum(v.stats.cache_hits.values()) for k, v in d.items()}
out["misses"] = {k: sum(v.stats.cache_misses.values()) for k, v in d.items()}
print(json.dumps(out))
"""


def _write(root: Path, rel: str, text: str) -> None:
    p = root / rel
    p.parent.mkdir(parents=True, exist_ok=True)
    p.write_text(textwrap.dedent(text))


@pytest.fixture()
def project(tmp_path: Path) -> Path:
    _write(tmp_path, "tplug/__init__.py", "")
    _write(tmp_path, "tplug/helpers.py", HELPERS)
    _write(tmp_path, "tplug/stages.py", STAGES)
    _write(tmp_path, "tloop/__init__.py", "")
    _write(tmp_path, "tloop/loop.py", LOOP)
    _write(tmp_path, "main.py", MAIN)
    return tmp_path


def _run(root: Path) -> dict:
    env = dict(os.environ, NUMBA_CACHE_DIR=str(root / "nbcache"), PYTHONPATH=str(root), PYTHONDONTWRITEBYTECODE="1")
    env.pop("NUMBA_DISABLE_JIT", None)
    p = subprocess.run([sys.executable, str(root / "main.py")], env=env, capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr[-2000:]
    return json.loads(p.stdout.strip().splitlines()[-1])


def _cache_files(root: Path) -> dict[str, int]:
    return {str(p): p.stat().st_mtime_ns for p in (root / "nbcache").rglob("*") if p.suffix in (".nbi", ".nbc")}


def test_edit_in_another_module_is_seen_and_an_unchanged_rerun_hits(project: Path) -> None:
    first = _run(project)
    assert (first["stage"], first["loop"]) == (7.0, 20.0)  # 2*3+1, (2*3+1) + (2*6+1)
    assert first["misses"] == {"stage": 1, "loop": 1}
    files = _cache_files(project)
    assert files

    again = _run(project)  # nothing changed: every function from the cache, nothing written
    assert (again["stage"], again["loop"]) == (7.0, 20.0)
    assert again["hits"] == {"stage": 1, "loop": 1} and again["misses"] == {"stage": 0, "loop": 0}
    assert _cache_files(project) == files

    # the helper's body, in a module neither the stage's nor the loop's
    _write(project, "tplug/helpers.py", HELPERS.replace("return SCALE * x", "return SCALE * x + 100.0"))
    edited = _run(project)
    assert (edited["stage"], edited["loop"]) == (107.0, 220.0)
    assert edited["misses"] == {"stage": 1, "loop": 1}

    # a non-dispatcher global: numba freezes it into the code, and no dispatcher's bytecode changes
    _write(project, "tplug/helpers.py", HELPERS.replace("SCALE = 2.0", "SCALE = 3.0"))
    const = _run(project)
    assert (const["stage"], const["loop"]) == (10.0, 29.0)  # 3*3+1, (3*3+1) + (3*6+1)

    # and the cache does not grow with edits: the stale index and its data files are overwritten
    assert len(_cache_files(project)) == len(files)


def test_sources_hash_covers_every_py_file_of_the_package(tmp_path: Path, monkeypatch) -> None:
    _write(tmp_path, "thash/__init__.py", "")
    _write(tmp_path, "thash/sub/consts.py", "K = 1\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    import thash  # noqa: F401

    before = jit.sources_hash("thash")
    assert jit.sources_hash("thash") == before  # memoised
    _write(tmp_path, "thash/sub/consts.py", "K = 2\n")
    assert jit.sources_hash("thash") == before  # once per process...
    jit.forget_sources()
    assert jit.sources_hash("thash") != before  # ...until forgotten
    sys.modules.pop("thash")


def test_compiled_loop_is_keyed_by_the_packages_of_its_stages(tmp_path: Path, monkeypatch) -> None:
    _write(tmp_path, "tstage/__init__.py", "")
    _write(
        tmp_path,
        "tstage/ctl.py",
        "from fuzzy_mujoco.jit import stage\n\n\n@stage\ndef torque(p, s, t, sig, u, diag):\n    u[0] = 1.0\n",
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    from tstage.ctl import torque

    ch = C.Chain(
        C.no_events, C.ideal_sensor, C.ideal_sensor, torque, C.no_events,
        C.clip_actuator, C.no_events, C.no_events, C.mj_step_stage,
    )  # fmt: skip
    loop = C.compiled_loop(ch)  # only built, never compiled here
    assert loop._cache.packages == ("fuzzy_mujoco", "tstage")
    assert C.run_chain._cache.packages == ("fuzzy_mujoco",)
    for m in ("tstage.ctl", "tstage"):
        sys.modules.pop(m)


def test_stabilise_rekeys_a_plugins_own_njit_helpers(tmp_path: Path, monkeypatch) -> None:
    _write(tmp_path, "trawplug/__init__.py", "")
    _write(
        tmp_path,
        "trawplug/raw.py",
        "from numba import njit\n\n\n@njit(cache=True)\ndef twice(x):\n    return 2.0 * x\n",
    )
    _write(tmp_path, "trawplug/uncached.py", "from numba import njit\n\n\n@njit\ndef thrice(x):\n    return 3.0 * x\n")
    _write(
        tmp_path,
        "trawplug/ctl.py",
        "from numba import njit\nfrom trawplug.raw import twice\nfrom trawplug.uncached import thrice\n\n\n"
        "@njit(cache=True)\ndef torque(x):\n    return twice(x) + thrice(x)\n",
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    from trawplug import ctl, raw, uncached

    assert not isinstance(ctl.torque._cache, jit.SourceKeyedCache)
    jit.stabilise(ctl.torque)
    for d in (ctl.torque, raw.twice):  # the stage and the helper it calls: numba's cache, re-keyed
        assert isinstance(d._cache, jit.SourceKeyedCache) and d._cache.packages == ("fuzzy_mujoco", "trawplug")
    assert not isinstance(uncached.thrice._cache, jit.SourceKeyedCache)  # no disk cache asked: none given
    for m in ("trawplug.ctl", "trawplug.raw", "trawplug.uncached", "trawplug"):
        sys.modules.pop(m)
