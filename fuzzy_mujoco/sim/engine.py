"""One entry point for running a resolved config, whichever engine runs it.

``sim.engine: auto`` (the default) uses the compiled path (:mod:`fuzzy_mujoco.sim.compiled`) when it
supports the config and the readable numpy reference (:func:`fuzzy_mujoco.sim.runner.simulate`)
otherwise (plugins, gaussian sets, custom plants); ``reference`` and ``compiled`` force one
(``compiled`` on an unsupported config is a ConfigError naming the reason).
"""

from __future__ import annotations

from typing import Any, Mapping

from fuzzy_mujoco.sim.runner import RunResult


def run(cfg: Mapping[str, Any], **kwargs: Any) -> RunResult:
    """Run ``cfg`` (same keyword arguments as :func:`fuzzy_mujoco.sim.runner.simulate`)."""
    from fuzzy_mujoco.sim.compiled import run as _run

    return _run(cfg, **kwargs)
