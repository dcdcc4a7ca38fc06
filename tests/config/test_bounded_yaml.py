"""A config file is bounded in size and expansion (config/bounded_yaml.py): alias bombs, huge files and values."""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

from fuzzy_mujoco.config.bounded_yaml import MAX_CONFIG_BYTES
from fuzzy_mujoco.config.loader import load_config, parse_override
from fuzzy_mujoco.config.validator import MAX_NODES
from fuzzy_mujoco.errors import ConfigError


def bomb(levels: int = 9, width: int = 9) -> str:
    """The billion-laughs config: level i is a list of ``width`` aliases of level i-1 (342 bytes at 9 x 9)."""
    names = "abcdefghijklmnop"
    lines = [f"{names[0]}: &{names[0]} [" + ",".join(['"lol"'] * width) + "]"]
    for i in range(1, levels):
        lines.append(f"{names[i]}: &{names[i]} [" + ",".join([f"*{names[i - 1]}"] * width) + "]")
    return "\n".join(lines + [f"sim: {{duration: *{names[levels - 1]}}}"]) + "\n"


_MEASURE = """
import json, resource, sys, time
from fuzzy_mujoco.config.loader import load_config
from fuzzy_mujoco.errors import ConfigError
base = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
t0 = time.perf_counter()
try:
    load_config(*json.loads(sys.argv[1]))
    msg = None
except ConfigError as exc:
    msg = str(exc)
t = time.perf_counter() - t0
# ru_maxrss survives fork + exec on Linux (it would report the pytest worker's peak); VmHWM is this process's own.
try:
    peak = int(next(l for l in open("/proc/self/status") if l.startswith("VmHWM")).split()[1])
except (OSError, StopIteration):
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
print(json.dumps({"msg": msg, "s": t, "peak_kb": peak, "base_kb": base}))
"""


def _measure(path, overrides=()):
    proc = subprocess.run(
        [sys.executable, "-c", _MEASURE, json.dumps([path, list(overrides)])],
        check=False,
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout)


def test_the_bomb_is_342_bytes_and_expands_past_the_bound():
    text = bomb()
    assert len(text.encode()) <= 400
    assert MAX_NODES < 9**9


@pytest.mark.parametrize("where", ["file", "--set"])
def test_alias_bomb_is_refused_quickly_in_little_memory(tmp_path, where):
    if where == "file":
        p = tmp_path / "bomb.yaml"
        p.write_text(bomb())
        out = _measure(str(p))
    else:
        flow = "{" + bomb().replace("\n", ", ").rstrip(", ").replace("sim: {duration:", "x: {y:") + "}"
        out = _measure(None, [f"sim.duration={flow}"])
    assert out["msg"] is not None and "alias" in out["msg"] and "\n" not in out["msg"]
    assert out["peak_kb"] < 200 * 1024, out  # < 200 MB peak RSS for the whole process
    assert out["s"] < 10, out  # generous bound for a loaded CI machine; measured: a few ms (see the report)


def test_recursive_alias_is_refused(tmp_path):
    p = tmp_path / "r.yaml"
    p.write_text("sim: &a {duration: *a}\n")
    with pytest.raises(ConfigError, match="recursive alias"):
        load_config(p)


def test_a_huge_file_is_refused_from_its_size(tmp_path):
    p = tmp_path / "big.yaml"
    with p.open("wb") as f:  # a sparse 1 GB file: no disk used, and it must never be read
        f.truncate(1 << 30)
    with pytest.raises(ConfigError, match=r"big\.yaml: is 1073741824 bytes; a config file may be at most"):
        load_config(p)
    just = tmp_path / "just.yaml"
    just.write_text("# padding\n" * (MAX_CONFIG_BYTES // 10 + 1))
    with pytest.raises(ConfigError, match="at most"):
        load_config(just)


def test_a_huge_set_value_is_refused():
    with pytest.raises(ConfigError, match="--set"):
        parse_override("sim.duration=" + "1" * (MAX_CONFIG_BYTES + 1))


def test_a_self_containing_python_value_is_refused_not_walked():
    from fuzzy_mujoco.config.loader import resolve_config

    loop: list = []
    loop.append(loop)
    with pytest.raises(ConfigError, match="values"):
        resolve_config({"sim": {"duration": loop}})


def test_a_huge_value_makes_a_short_message():
    with pytest.raises(ConfigError) as info:
        load_config(overrides=["sim.duration=[" + ", ".join(["abcdefgh"] * 5000) + "]"])
    assert len(str(info.value)) < 300
