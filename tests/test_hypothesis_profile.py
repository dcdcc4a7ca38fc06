"""Hypothesis is deterministic in CI and keeps its search locally (tests/conftest.py, issue 20 item 9)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

CONFTEST = Path(__file__).with_name("conftest.py")

PROBE = """
import importlib.util, json, sys
spec = importlib.util.spec_from_file_location("probe_conftest", sys.argv[1])
mod = importlib.util.module_from_spec(spec)
spec.loader.exec_module(mod)
from hypothesis import HealthCheck, given, settings, strategies as st

seen = []


@settings(max_examples=25, suppress_health_check=list(HealthCheck))
@given(st.integers(-10**9, 10**9), st.text(max_size=5))
def probe(n, s):
    seen.append([n, s])


probe()
d = settings.default
print(json.dumps({"seen": seen, "derandomize": d.derandomize, "database": d.database is not None}))
"""


def _probe(tmp_path: Path, **env: str) -> dict:
    e = {k: v for k, v in os.environ.items() if k not in ("CI", "HYPOTHESIS_PROFILE")}
    e.update(env)
    p = subprocess.run(
        [sys.executable, "-c", PROBE, str(CONFTEST)], cwd=tmp_path, env=e, capture_output=True, text=True, timeout=120
    )
    assert p.returncode == 0, p.stderr[-2000:]
    return json.loads(p.stdout.strip().splitlines()[-1])


def test_ci_profile_is_a_fixed_seed_without_a_database(tmp_path: Path) -> None:
    a = _probe(tmp_path, CI="true")
    b = _probe(tmp_path, CI="1")
    assert a["derandomize"] and not a["database"]
    assert a["seen"] == b["seen"] and len(a["seen"]) >= 10  # the same examples, run after run
    # no example database to share between runs (.hypothesis/constants is only a cache of the constants
    # Hypothesis reads from the imported source, a function of the code)
    assert not (tmp_path / ".hypothesis" / "examples").exists()


def test_local_profile_keeps_the_random_search_and_its_database(tmp_path: Path) -> None:
    for env in ({}, {"CI": "false"}):
        d = _probe(tmp_path, **env)
        assert not d["derandomize"] and d["database"]
    forced = _probe(tmp_path, CI="true", HYPOTHESIS_PROFILE="dev")
    assert not forced["derandomize"]
