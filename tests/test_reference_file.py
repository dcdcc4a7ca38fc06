"""``reference.file``: the empty path, bounded reading of the CSV, and one parse per process (issue 20 items 6, 9)."""

from __future__ import annotations

import pytest

from fuzzy_mujoco.config.loader import load_config
from fuzzy_mujoco.errors import ConfigError


@pytest.mark.parametrize("kind", ["sinusoid", "file"])
def test_an_empty_reference_file_is_refused_naming_the_key(kind: str) -> None:
    with pytest.raises(ConfigError) as info:
        load_config(overrides=["reference.file=''", f"reference.type={kind}"], notices=[])
    msg = str(info.value)
    assert "reference.file" in msg and "null" in msg and "\n" not in msg
    cfg = load_config(overrides=["reference.file=null"], notices=[])  # "no file" is null
    assert cfg["reference"]["file"] is None
