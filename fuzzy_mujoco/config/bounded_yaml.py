"""YAML that cannot hurt: the safe loader (no tag runs code), a bounded size and a bounded expansion.

A config is read in bounded work and memory whatever it holds:

- a file larger than :data:`MAX_CONFIG_BYTES` is refused from its size, before it is read;
- :class:`BoundedLoader` counts the values of the document *as aliases would expand them* while it
  composes, from each anchor's size, and refuses past :data:`MAX_NODES`: a 342-byte alias bomb (nine
  levels of ``&a [*b, *b, ...]``) is refused after composing a few dozen nodes, never expanded;
- an alias to an anchor that is still being composed (a structure that contains itself) is refused.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import yaml

from fuzzy_mujoco.config.validator import MAX_NODES
from fuzzy_mujoco.errors import ConfigError

MAX_CONFIG_BYTES = 1 << 20  # 1 MiB; the largest real config is a few kB


class BoundedLoader(yaml.SafeLoader):
    """``yaml.SafeLoader`` that refuses documents of more than :data:`MAX_NODES` values after alias expansion."""

    def __init__(self, stream: Any):
        super().__init__(stream)
        self._count = 0
        self._sizes: dict[int, int] = {}  # id(node) -> its size expanded (set once the node is composed)

    def _add(self, n: int) -> None:
        self._count += n
        if self._count > MAX_NODES:
            raise ConfigError(f"more than {MAX_NODES} values after expanding aliases (an alias bomb?); refused")

    def compose_node(self, parent: Any, index: Any) -> Any:
        if self.check_event(yaml.AliasEvent):
            node = super().compose_node(parent, index)
            size = self._sizes.get(id(node))
            if size is None:
                raise ConfigError("an alias refers to the structure that contains it (a recursive alias); refused")
            self._add(size)
            return node
        start = self._count
        self._add(1)
        node = super().compose_node(parent, index)
        self._sizes[id(node)] = self._count - start
        return node


def _yaml_message(exc: yaml.YAMLError) -> str:
    mark = getattr(exc, "problem_mark", None)
    where = f"line {mark.line + 1}, column {mark.column + 1}: " if mark else ""
    problem = getattr(exc, "problem", None) or (str(exc).splitlines() or [""])[0]
    return f"YAML syntax error: {where}{problem[:200]}"


def parse_yaml(text: str, source: str, key: str | None = None) -> Any:
    """``text`` parsed by :class:`BoundedLoader`; ConfigError (naming ``source``) for bad or hostile YAML."""
    if len(text) > MAX_CONFIG_BYTES:
        raise ConfigError(f"is {len(text)} characters; at most {MAX_CONFIG_BYTES} are accepted", key=key, source=source)
    loader = None
    try:
        loader = BoundedLoader(text)
        return loader.get_single_data()
    except yaml.YAMLError as exc:
        raise ConfigError(_yaml_message(exc), key=key, source=source) from None
    except ConfigError as exc:
        exc.source, exc.key = source, key
        exc.args = (str(exc),)
        raise
    except RecursionError:  # nesting deeper than the parser's recursion allows
        raise ConfigError("nested too deeply; refused", key=key, source=source) from None
    finally:
        if loader is not None:
            loader.dispose()


def packaged_hint(path: Path) -> str:
    """``"; the packaged study studies/timestep has that name: ..."`` when a packaged file is called so.

    A packaged name works from any folder; a path into the source tree only from the repository's root.
    """
    from fuzzy_mujoco.io.resources import config_path

    try:
        root = config_path("paper/ex1_controller1.yaml").parent.parent
    except Exception:  # noqa: BLE001  # nosec B110  # no packaged configs: no hint
        return ""
    name = path.name if path.suffix in (".yaml", ".yml") else path.name + ".yaml"
    for folder, what, lister in (
        ("studies", "study", "fuzzy-mujoco configs --studies"),
        ("paper", "experiment", "fuzzy-mujoco configs"),
        ("robust", "experiment", "fuzzy-mujoco configs"),
    ):
        if (root / folder / name).is_file():
            packaged = f"{folder}/{Path(name).stem}"
            return (
                f"; the packaged {what} {packaged} has that name: use {packaged} (from any folder; {lister} lists them)"
            )
    return ""


def read_yaml(path: str | Path) -> dict[str, Any]:
    """Read one YAML mapping from a file, bounded in size and expansion (see the module docstring)."""
    path = Path(path)
    src = str(path)
    if not path.exists():
        hint = f"; to override a key, write --set {src}" if "=" in src and not src.startswith("=") else ""
        raise ConfigError(f"file not found{hint or packaged_hint(path)}", source=src)
    if path.is_dir():
        raise ConfigError("is a folder, expected a YAML file", source=src)
    try:
        size = path.stat().st_size
        if size > MAX_CONFIG_BYTES:
            raise ConfigError(
                f"is {size} bytes; a config file may be at most {MAX_CONFIG_BYTES} bytes (1 MiB)", source=src
            )
        with path.open("rb") as f:
            data = f.read(MAX_CONFIG_BYTES + 1)  # bounded even when the size lies (a device, a pipe)
        if len(data) > MAX_CONFIG_BYTES:
            raise ConfigError(f"is more than {MAX_CONFIG_BYTES} bytes (1 MiB); refused", source=src)
        text = data.decode("utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"cannot read: {exc.__class__.__name__}: {str(exc)[:200]}", source=src) from None
    data = parse_yaml(text, src)
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise ConfigError(f"expected a mapping at the top level, got {type(data).__name__}", source=src)
    return data
