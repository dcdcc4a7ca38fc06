"""One entry point for running a resolved config, whichever engine runs it.

``sim.engine: auto`` (the default) uses the compiled path (:mod:`fuzzy_mujoco.fast`) when it
supports the config and the readable numpy reference (:func:`fuzzy_mujoco.runner.simulate`)
otherwise (plugins, gaussian sets, custom plants); ``reference`` and ``compiled`` force one
(``compiled`` on an unsupported config is a ConfigError naming the reason).
"""

from __future__ import annotations

from typing import Any, Mapping

from .runner import RunResult


def run(cfg: Mapping[str, Any], **kwargs: Any) -> RunResult:
    """Run ``cfg`` (same keyword arguments as :func:`fuzzy_mujoco.runner.simulate`)."""
    from .fast.engine import run as _run

    return _run(cfg, **kwargs)
