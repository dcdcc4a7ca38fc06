"""Running an experiment: config → checks → engine → metrics → run folder. The CLI calls only this.

:func:`run` does, in order: resolve and validate the config (every error before anything is made); check
where rerun data would go (:mod:`fuzzy_mujoco.viz.viewer`); make the run folder in a hidden staging place
(:class:`fuzzy_mujoco.io.run_folder.RunFolder`); start the sinks; step the engine with SIGINT/SIGTERM
turned into a clean stop (the engine finishes the run as it finishes every run, a sweep's included:
metrics, verdict and MuJoCo's warnings from the run's own config, :mod:`fuzzy_mujoco.sim.run_finish`);
write the files (:func:`fuzzy_mujoco.io.run_folder.write_run`) and move the folder into place. A run that
fails to start leaves no folder behind.
"""

from __future__ import annotations

import contextlib
import dataclasses
import os
import signal
import threading
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from fuzzy_mujoco.api.configs import (
    ConfigLike,
    OverridesLike,
    load_plan,
    override_keys,
    override_strings,
    warn_config,
)
from fuzzy_mujoco.errors import ConfigError, FuzzyMujocoError, one_line
from fuzzy_mujoco.io.result import RunResult
from fuzzy_mujoco.viz import viewer

Notice = Callable[[str], None]
NETWORK_FLUSH_TIMEOUT = 10.0  # s: a viewer that went away must not hold the run's end for long


@dataclass(frozen=True)
class RerunOptions:
    """Where a run's rerun recording goes.

    Attributes
    ----------
    mode
        ``off``, ``save`` (``run.rrd`` in the run folder), ``spawn`` (start the bundled viewer) or
        ``connect`` (stream to a running viewer); None keeps ``output.rerun`` of the config.
    url
        The viewer's gRPC URL for ``connect``; given here (the command line) it may name another machine.
    fallback
        What to do when the viewer cannot be reached or opened: ``fail`` before the run (default) or ``save``
        (go on and save ``run.rrd``).
    bind
        Address a spawned viewer listens on (default 127.0.0.1).
    """

    mode: str | None = None
    url: str | None = None
    fallback: str = "fail"
    bind: str = viewer.DEFAULT_BIND

    @classmethod
    def coerce(cls, value: RerunOptions | str | None) -> RerunOptions:
        """A RerunOptions from a mode name, None or a RerunOptions; ConfigError for anything else."""
        from fuzzy_mujoco.config.loader import RERUN_MODES

        opts = cls(mode=value) if value is None or isinstance(value, str) else value
        if not isinstance(opts, cls):
            raise ConfigError(f"expected a mode name or RerunOptions, got {type(value).__name__}", source="rerun")
        if opts.mode is not None and opts.mode not in RERUN_MODES:
            raise FuzzyMujocoError(
                f"--rerun: expected one of {', '.join(RERUN_MODES)} (connect may take a URL), got {opts.mode!r}"
            )
        if opts.fallback not in viewer.FALLBACKS:
            raise FuzzyMujocoError(
                f"--rerun-fallback: expected one of {', '.join(viewer.FALLBACKS)}, got {opts.fallback!r}"
            )
        return opts


@dataclass
class Prepared:
    """A config checked and ready to run: its plan (``plan.cfg`` the resolved config), warnings, and where
    rerun data goes."""

    plan: Any
    warnings: list[str]
    mode: str
    url: str | None

    @property
    def cfg(self) -> dict[str, Any]:
        """The resolved config (``config.yaml``)."""
        return self.plan.cfg

    def fall_back_to_save(self) -> None:
        """The viewer cannot be reached: save ``run.rrd`` instead (and say so in ``config.yaml``)."""
        from fuzzy_mujoco.config.plan_builder import with_output

        self.mode = "save"
        self.plan = with_output(self.plan, rerun="save")


def prepare(
    config: ConfigLike = None,
    overrides: OverridesLike = None,
    rerun: RerunOptions | str | None = None,
    notice: Notice | None = None,
    contact: bool = True,
) -> Prepared:
    """Resolve the config into its plan and check the rerun destination; nothing is created.

    ``contact`` False skips every network and display check (``validate``); the loopback policy is
    checked either way.
    """
    opts = RerunOptions.coerce(rerun)
    strings = override_strings(overrides)
    if opts.mode is not None:
        strings.append(f"output.rerun={opts.mode}")
    if opts.url is not None:
        strings.append(f"output.rerun_url={opts.url}")
    plan, warnings = load_plan(config, strings)
    prep = Prepared(plan, warnings, plan.output.rerun, plan.output.rerun_url)
    if prep.mode == "connect":
        prep.url = prep.url or viewer.DEFAULT_URL
        trusted = opts.url is not None or "output.rerun_url" in override_keys(strings) or not _is_path(config)
        viewer.check_url_allowed(prep.url, from_command_line=trusted)
    if contact and prep.mode in ("connect", "spawn"):
        try:
            if prep.mode == "connect":
                viewer.require_listening(prep.url or viewer.DEFAULT_URL)
            else:
                viewer.require_display("--rerun spawn")
        except FuzzyMujocoError as exc:
            if opts.fallback != "save":
                raise
            if notice is not None:
                notice(f"{str(exc).split(';')[0]}; --rerun-fallback save: saving run.rrd instead")
            prep.fall_back_to_save()
    return prep


def _is_path(config: ConfigLike) -> bool:
    """Whether ``config`` names a file (whose rerun URL must stay on this machine unless the command line says)."""
    return config is None or isinstance(config, (str, os.PathLike))


def build_experiment(plan: Any) -> Any:
    """The engine's experiment objects (plant, controller, ...) of a run's plan (or a resolved config).
    Asset and controller errors surface here, before any folder exists."""
    from fuzzy_mujoco.sim.experiment import Experiment

    return Experiment.from_config(plan)


@contextlib.contextmanager
def _signals_to(stop: Any, enabled: bool) -> Iterator[None]:
    """SIGINT/SIGTERM set ``stop`` (the run ends as interrupted and keeps what it has) while the block runs."""
    if not enabled or threading.current_thread() is not threading.main_thread():
        yield
        return
    old = {
        s: signal.signal(s, lambda signum, frame: stop(signal.Signals(signum).name))
        for s in (signal.SIGINT, signal.SIGTERM)
    }
    try:
        yield
    finally:
        for s, h in old.items():
            signal.signal(s, h)


def _viewer_url(prep: Prepared, opts: RerunOptions, notice: Notice | None) -> str | None:
    """The URL to stream to; None when a spawn failed and ``fallback`` is ``save`` (``prep.mode`` becomes save)."""
    if prep.mode == "connect":
        return prep.url
    try:
        return viewer.spawn_viewer(opts.bind)
    except FuzzyMujocoError as exc:
        if opts.fallback != "save":
            raise
        if notice is not None:
            notice(f"{exc}; --rerun-fallback save: saving run.rrd instead")
        prep.fall_back_to_save()
        return None


def _sinks(prep: Prepared, folder: Any, exp: Any, early: Any, opts: RerunOptions, notice: Notice | None) -> list[Any]:
    from fuzzy_mujoco.viz.rerun_log import RerunSink

    url = _viewer_url(prep, opts, notice) if prep.mode in ("connect", "spawn") else None
    if prep.mode == "off":
        return []
    if prep.mode == "save":
        if folder is None:
            raise ConfigError(
                "save needs a run folder: pass out= or runs_root= (or use spawn/connect)", key="output.rerun"
            )
        from fuzzy_mujoco.viz.rrd_writer import ProcessSink

        sink = early if early is not None else ProcessSink()
        return [sink.attach(folder.path, recording_id=folder.leaf, experiment=exp)]
    from fuzzy_mujoco.viz.rerun_log import SinkOptions

    options = SinkOptions(
        every=prep.plan.output.rerun_every,
        recording_id=folder.leaf if folder is not None else None,
        flush_timeout=NETWORK_FLUSH_TIMEOUT,
    )
    return [RerunSink("connect", url=url, experiment=exp, options=options)]


def _close_sinks(sinks: list[Any], notice: Notice | None) -> list[str]:
    problems = []
    for s in sinks:
        try:
            s.close()
        except Exception as exc:  # a viewer that went away must not lose the run
            problems.append(one_line(f"rerun: {exc}"))
    for p in problems:
        if notice is not None:
            notice(p)
    return problems


def run(
    config: ConfigLike = None,
    overrides: OverridesLike = None,
    *,
    out: str | Path | None = None,
    runs_root: str | Path | None = None,
    rerun: RerunOptions | str | None = None,
    progress: Callable[[float], None] | None = None,
    notice: Notice | None = None,
    stop: Any = None,
    catch_signals: bool = False,
) -> RunResult:
    """Run one experiment and return its result; with ``out`` or ``runs_root``, also write its run folder.

    Parameters
    ----------
    config
        A YAML path, a packaged name (``paper/ex1_controller3``), a dict or a loaded config; None: defaults.
    overrides
        ``["sim.duration=5"]`` or ``{"sim.duration": 5}``.
    out
        Write the run folder exactly here (must not exist).
    runs_root
        Write a new uniquely named run folder under this folder.
    rerun
        ``"off" | "save" | "spawn" | "connect"`` or :class:`RerunOptions`; None keeps ``output.rerun``.
    progress
        Called with the completed fraction (0-1) as the run goes.
    notice
        Called with one-line notices (config warnings, a cold numba compile, MuJoCo warnings, a viewer
        fallback). None: config warnings stay Python warnings.
    stop
        A :class:`fuzzy_mujoco.sim.engine.StopFlag`; when set, the run ends as ``interrupted``.
    catch_signals
        Turn SIGINT/SIGTERM into ``stop`` while the run steps (main thread only).

    Returns
    -------
    RunResult
        ``status``, ``message``, ``metrics`` (with ``tracking``), ``series``, ``config`` and ``run_dir``.

    Raises
    ------
    ConfigError
        For a bad config, override or argument (nothing is created).
    FuzzyMujocoError
        For a missing viewer, an existing ``out``, an unwritable folder (nothing is left behind).
    """
    opts = RerunOptions.coerce(rerun)
    early = None
    if opts.mode == "save" and (out is not None or runs_root is not None):
        from fuzzy_mujoco.viz.rrd_writer import ProcessSink

        early = ProcessSink()  # rerun's slow import in the child overlaps the checks below
    sinks: list[Any] = []
    folder = None
    try:
        prep = prepare(config, overrides, opts, notice)
        if notice is None:  # no one to tell: Python's warnings, as ConfigWarning
            warn_config(prep.warnings)
        else:
            for w in prep.warnings:
                notice(f"warning: {w}")
        exp = build_experiment(prep.plan)
        if out is not None or runs_root is not None:
            folder = _open_folder(prep.plan, out, runs_root)
        mode_written = prep.mode
        if early is not None and prep.mode != "save":
            early.abort()
            early = None
        sinks = _sinks(prep, folder, exp, early, opts, notice)
        early = None
        if prep.plan is not exp.plan:  # a viewer fallback: the run's config.yaml says save
            exp = dataclasses.replace(exp, plan=prep.plan)
        if folder is not None and prep.mode != mode_written:
            _write_resolved(folder, prep.cfg)
        result = _step(prep, exp, sinks, stop, catch_signals, progress, notice)
    except BaseException:
        if early is not None:
            early.abort()
        for s in sinks:
            with contextlib.suppress(Exception):
                getattr(s, "abort", s.close)()
        if folder is not None:
            folder.discard()
        raise
    return _save(result, prep.cfg, folder, sinks, notice)


def _write_resolved(folder: Any, cfg: Mapping[str, Any]) -> None:
    from fuzzy_mujoco.config.loader import dump_config
    from fuzzy_mujoco.io.run_folder import write_config

    write_config(folder.path, dump_config(cfg))


def _open_folder(plan: Any, out: str | Path | None, runs_root: str | Path | None) -> Any:
    """The staging run folder, holding the resolved ``config.yaml`` (the rrd writer child reads it)."""
    from fuzzy_mujoco.io.run_folder import RunFolder

    name = f"{plan.plant_type}-{plan.controller_type}"
    folder = RunFolder(out, root=runs_root if runs_root is not None else "runs", name=name)
    try:
        _write_resolved(folder, plan.cfg)
    except BaseException:
        folder.discard()
        raise
    return folder


def _step(
    prep: Prepared,
    exp: Any,
    sinks: list[Any],
    stop: Any,
    catch_signals: bool,
    progress: Callable[[float], None] | None,
    notice: Notice | None,
) -> RunResult:
    """Step and finish the run (:func:`fuzzy_mujoco.sim.engine.run`: metrics, verdict and MuJoCo's warnings
    from the run's own config, as in a sweep), with SIGINT/SIGTERM turned into ``stop`` if asked."""
    from fuzzy_mujoco.sim.engine import StopFlag
    from fuzzy_mujoco.sim.engine import run as engine_run

    if stop is None and catch_signals:
        stop = StopFlag()
    with _signals_to(stop, catch_signals):
        return engine_run(exp.plan, experiment=exp, sinks=tuple(sinks), stop=stop, progress=progress, notice=notice)


def _save(result: RunResult, cfg: dict[str, Any], folder: Any, sinks: list[Any], notice: Notice | None) -> RunResult:
    problems = []
    if folder is None:
        problems = _close_sinks(sinks, notice)
    else:
        from fuzzy_mujoco.io.run_folder import write_run

        try:
            for s in sinks:  # the rrd writer child closes run.rrd while the run's own files are written
                getattr(s, "finish", lambda: None)()
            write_run(folder.path, result)
            problems = _close_sinks(sinks, notice)
            result.run_dir = folder.commit()
        except BaseException:
            if notice is not None:
                notice(f"the run's files are kept in {folder.path}")
            raise
    if problems:
        result.extra["sink_problems"] = problems
    return result
