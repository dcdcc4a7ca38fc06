"""``output.rerun_url``: a config file may name only a loopback viewer; the command line may name any URL."""

from __future__ import annotations

import pytest

from fuzzy_mujoco.config.loader import load_config
from fuzzy_mujoco.errors import ConfigError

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


@pytest.mark.parametrize(
    "url",
    [
        "rerun+http://127.0.0.1:9876/proxy",
        "rerun+http://localhost:9876/proxy",
        "rerun+http://[::1]:9876/proxy",
        "rerun+http://127.5.0.1:9876/proxy",
    ],
)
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
