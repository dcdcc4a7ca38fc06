"""Inputs that cannot hurt (issue 13): bounded size and expansion, no code, no silent coercion, no remote URL."""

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
    proc = subprocess.run([sys.executable, "-c", _MEASURE, json.dumps([path, list(overrides)])],
                          check=False, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout)


def test_the_bomb_is_342_bytes_and_expands_past_the_bound():
    text = bomb()
    assert len(text.encode()) <= 400
    assert 9 ** 9 > MAX_NODES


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


@pytest.mark.parametrize("override, key, fragment", [
    ("controller.fuzzy.universes.q1.lo=[1]", "controller.fuzzy.universes.q1.lo", "expected a finite number"),
    ("controller.fuzzy.universes.q1.lo=abc", "controller.fuzzy.universes.q1.lo", "expected a finite number"),
    ("controller.fuzzy.universes.q1.n_sets=2.5", "controller.fuzzy.universes.q1.n_sets", "expected an integer"),
    ("controller.fuzzy.universes.q1.n_sets=1", "controller.fuzzy.universes.q1.n_sets", ">= 2"),
    ("controller.fuzzy.universes.q1.kind=boxy", "controller.fuzzy.universes.q1.kind", "triangular"),
    ("controller.fuzzy.universes.q1.nsets=3", "controller.fuzzy.universes.q1", "did you mean 'n_sets'"),
    ("controller.fuzzy.universes.q1=3", "controller.fuzzy.universes.q1", "expected a mapping"),
    ("controller.fuzzy.universe.n_sets=2.5", "controller.fuzzy.universe.n_sets", "expected an integer"),
])
def test_bad_universe_values_are_config_errors(override, key, fragment):
    with pytest.raises(ConfigError) as info:
        load_config(overrides=[override])
    assert info.value.key == key and fragment in str(info.value), str(info.value)
    assert str(info.value).startswith("--set: ")


@pytest.mark.parametrize("override", ["controller.fuzzy.universes.q1.lo=[1]", "controller.fuzzy.universes.q1.lo=abc",
                                      "controller.fuzzy.universes.q1.n_sets=2.5"])
def test_bad_universe_values_exit_2_without_traceback(tmp_path, override):
    proc = subprocess.run([sys.executable, "-m", "fuzzy_mujoco", "validate", "--set", override],
                          check=False, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1 and override.split("=")[0] in proc.stderr


def test_set_without_equals_says_key_value():
    with pytest.raises(ConfigError, match="^--set: expected KEY=VALUE"):
        parse_override("sim.duration")


REMOTE = "rerun+http://192.0.2.7:9876/proxy"  # TEST-NET-1: never routed, and no test connects anyway


def test_a_config_file_may_not_name_a_remote_viewer(tmp_path):
    p = tmp_path / "c.yaml"
    p.write_text(f"output:\n  rerun: connect\n  rerun_url: {REMOTE}\n")
    with pytest.raises(ConfigError) as info:
        load_config(p)
    msg = str(info.value)
    assert msg.startswith(f"{p}: output.rerun_url:") and "--rerun connect URL" in msg
    assert load_config(p, [f"output.rerun_url={REMOTE}"])["output"]["rerun_url"] == REMOTE  # the command line may
    assert load_config(overrides=["output.rerun=connect", f"output.rerun_url={REMOTE}"])["output"]["rerun_url"]


@pytest.mark.parametrize("url", ["rerun+http://127.0.0.1:9876/proxy", "rerun+http://localhost:9876/proxy",
                                 "rerun+http://[::1]:9876/proxy", "rerun+http://127.5.0.1:9876/proxy"])
def test_a_config_file_may_name_a_loopback_viewer(tmp_path, url):
    p = tmp_path / "c.yaml"
    p.write_text(f"output:\n  rerun: connect\n  rerun_url: '{url}'\n")
    assert load_config(p)["output"]["rerun_url"] == url


def test_a_file_with_a_remote_url_and_connect_from_the_command_line_is_refused(tmp_path):
    p = tmp_path / "c.yaml"
    p.write_text(f"output:\n  rerun: save\n  rerun_url: {REMOTE}\n")
    assert load_config(p)["output"]["rerun"] == "save"  # the URL is not used by save
    with pytest.raises(ConfigError, match="output.rerun_url"):
        load_config(p, ["output.rerun=connect"])


def test_rerun_url_must_be_a_url():
    for bad in ("42", "not a url", "[1]"):
        with pytest.raises(ConfigError, match="output.rerun_url: expected a URL"):
            load_config(overrides=[f"output.rerun_url={bad}"])


def test_a_run_of_more_steps_than_can_be_recorded_is_refused_at_validation():
    from fuzzy_mujoco.config.schema import MAX_STEPS

    with pytest.raises(ConfigError, match=r"sim\.duration: .* steps; a run records every step"):
        load_config(overrides=["sim.duration=1e9"])
    assert load_config(overrides=[f"sim.duration={MAX_STEPS * 1e-3:g}"])["sim"]["duration"] == MAX_STEPS * 1e-3


def test_a_key_value_given_as_the_config_path_says_to_use_set():
    with pytest.raises(ConfigError, match=r"^sim\.duration=5: file not found; to override a key, write --set"):
        load_config("sim.duration=5")
