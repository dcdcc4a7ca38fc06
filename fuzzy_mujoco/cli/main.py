"""The ``fuzzy-mujoco`` command line: argument parsing and printing over :mod:`fuzzy_mujoco.api`.

Exit codes: 0 completed (also "completed, not tracking"); 1 an unexpected internal error; 2 bad input
(config, arguments, files, assets, an unreachable ``--rerun connect`` URL); 3 the run diverged; 4 the run
was interrupted (SIGINT/SIGTERM); 5 the environment cannot do what was asked (no display for a viewer).
No command prints a traceback: an internal error is one line too (``FUZZY_MUJOCO_DEBUG=1`` shows it).
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Callable, Sequence
from typing import NoReturn

from fuzzy_mujoco import __version__
from fuzzy_mujoco.cli import benchmark as benchmark_cli
from fuzzy_mujoco.cli.check import add_parser as add_check_parser
from fuzzy_mujoco.cli.check import cmd_check
from fuzzy_mujoco.cli.exits import (  # noqa: F401  (re-exported: the command's exit codes)
    EXIT_BAD_INPUT,
    EXIT_CODES,
    EXIT_DIVERGED,
    EXIT_ENVIRONMENT,
    EXIT_INTERNAL,
    EXIT_INTERRUPTED,
    EXIT_OK,
    STATUS_EXIT,
)
from fuzzy_mujoco.cli.inspect import add_parsers as add_inspect_parsers
from fuzzy_mujoco.cli.inspect import handlers as inspect_handlers
from fuzzy_mujoco.cli.plants import add_parsers as add_plants_parsers
from fuzzy_mujoco.cli.plants import handlers as plants_handlers
from fuzzy_mujoco.cli.run import Progress, cmd_run, summary_line  # noqa: F401  (re-exported)
from fuzzy_mujoco.cli.run import add_parser as add_run_parser
from fuzzy_mujoco.cli.run import handlers as run_handlers
from fuzzy_mujoco.cli.study import add_parsers as add_study_parsers
from fuzzy_mujoco.cli.study import handlers as study_handlers
from fuzzy_mujoco.cli.warmup import add_parser as add_warmup_parser
from fuzzy_mujoco.cli.warmup import handlers as warmup_handlers


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors (no usage block), exit code 2 like every bad input."""

    def error(self, message: str) -> NoReturn:
        from fuzzy_mujoco.errors import one_line

        self.exit(EXIT_BAD_INPUT, f"fuzzy-mujoco: error: {one_line(message)} (see fuzzy-mujoco --help)\n")


def _parser() -> argparse.ArgumentParser:
    ap = _Parser(
        prog="fuzzy-mujoco",
        description="Adaptive fuzzy control of MIMO plants in MuJoCo (Boulkroune et al., 2009).",
        epilog="exit codes: 0 completed, 1 internal error, 2 bad input, 3 diverged, 4 interrupted, "
        "5 unsuitable environment (e.g. no display)",
    )
    ap.add_argument("--version", action="version", version=f"fuzzy-mujoco {__version__}")
    sub = ap.add_subparsers(dest="command", parser_class=_Parser, metavar="COMMAND")
    add_run_parser(sub)
    val = sub.add_parser("validate", help="check a config and print it fully resolved")
    val.add_argument("config", nargs="?", help="YAML file or packaged experiment; built-in defaults when omitted")
    val.add_argument(
        "--set", dest="sets", action="append", default=[], metavar="KEY=VALUE", help="override a dotted key, as for run"
    )
    cfgs = sub.add_parser("configs", help="list the packaged experiments (paper figure, plant, controller, timestep)")
    cfgs.add_argument(
        "--studies", action="store_true", help="list the packaged sweep specs instead (fuzzy-mujoco sweep NAME)"
    )
    sub.add_parser("controllers", help="list the available controllers (and plugins that do not load)")
    add_check_parser(sub)
    add_inspect_parsers(sub)
    add_study_parsers(sub)
    benchmark_cli.add_parsers(sub)
    add_plants_parsers(sub)
    add_warmup_parser(sub)
    return ap


def cmd_validate(args: argparse.Namespace) -> int:
    """``fuzzy-mujoco validate``: the resolved config on stdout, warnings on stderr; the model compiles too."""
    from fuzzy_mujoco.api.running import build_experiment, prepare
    from fuzzy_mujoco.config.loader import dump_config

    prep = prepare(args.config, args.sets, contact=False)
    for w in prep.warnings:
        print(f"fuzzy-mujoco: warning: {w}", file=sys.stderr)
    build_experiment(prep.plan)
    sys.stdout.write(dump_config(prep.cfg))
    return EXIT_OK


def cmd_configs(args: argparse.Namespace) -> int:
    """``fuzzy-mujoco configs``: one line per packaged experiment (``--studies``: per packaged sweep spec)."""
    from fuzzy_mujoco.api import list_configs, list_studies

    if getattr(args, "studies", False):
        studies = list_studies()
        width = max((len(n) for n, _ in studies), default=0)
        for name, desc in studies:
            print(f"{name:<{width}}  {desc}".rstrip())
        return EXIT_OK
    for info in list_configs():
        print(info.line())
    return EXIT_OK


def split_value_hint(argv: Sequence[str]) -> str | None:
    """A hint when a ``--set`` value was cut at a space by the shell (``--set k=[0.5, 0.5]``), else None.

    The cut shows as brackets or braces that do not close; the hint quotes the value put back together.
    """
    for i, arg in enumerate(argv[:-1]):
        if arg != "--set" or "=" not in argv[i + 1]:
            continue
        value = argv[i + 1]
        if _balance(value) <= 0:
            continue
        parts, j = [value], i + 2
        while j < len(argv) and _balance(" ".join(parts)) > 0 and not argv[j].startswith("--"):
            parts.append(argv[j])
            j += 1
        joined = " ".join(parts)
        fix = f"--set '{joined}'" if _balance(joined) == 0 else f"--set '{value} ...'"
        return (
            f"--set {value}: the value does not close its brackets; the shell split it at a space. "
            f"Quote it: {fix} (or write it without spaces)"
        )
    return None


def _balance(text: str) -> int:
    return text.count("[") - text.count("]") + text.count("{") - text.count("}")


def cmd_controllers(args: argparse.Namespace) -> int:
    """``fuzzy-mujoco controllers``: the names ``controller.type`` accepts."""
    from fuzzy_mujoco.api.catalog import list_controllers

    print("\n".join(r.line() for r in list_controllers()))
    return EXIT_OK


def _handlers() -> dict[str, Callable[[argparse.Namespace], int]]:
    return {
        **run_handlers(),
        "validate": cmd_validate,
        "configs": cmd_configs,
        "controllers": cmd_controllers,
        "check": cmd_check,
        **inspect_handlers(),
        **study_handlers(),
        **benchmark_cli.handlers(),
        **plants_handlers(),
        **warmup_handlers(),
    }


def _silence_stdout() -> None:
    """Point stdout at ``os.devnull`` after its reader went away, so the interpreter's last flush of what
    is still buffered does not raise ``BrokenPipeError`` again (the recipe of Python's ``signal`` docs)."""
    try:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)
    except (OSError, ValueError, AttributeError):  # no real stdout (an in-process caller's replacement)
        sys.stdout = open(os.devnull, "w")  # noqa: SIM115 - lives as long as the process


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``fuzzy-mujoco`` console script; returns the exit code (:data:`EXIT_CODES`)."""
    from fuzzy_mujoco.api.words import cli_words
    from fuzzy_mujoco.errors import FuzzyMujocoError, one_line

    hint = split_value_hint(list(sys.argv[1:] if argv is None else argv))
    if hint is not None:
        print(f"fuzzy-mujoco: error: {one_line(hint)}", file=sys.stderr)
        return EXIT_BAD_INPUT
    try:
        args = _parser().parse_args(argv)
    except SystemExit as exc:  # --help, --version and argparse errors
        return exc.code if isinstance(exc.code, int) else EXIT_BAD_INPUT
    if args.command is None:
        _parser().print_help()
        return EXIT_BAD_INPUT
    try:
        with cli_words():  # errors keep the flags' names (--set, --out), not the API's
            return _handlers()[args.command](args)
    except FuzzyMujocoError as exc:
        from fuzzy_mujoco.viz.viewer import UnsuitableEnvironment

        print(f"fuzzy-mujoco: error: {one_line(str(exc))}", file=sys.stderr)
        return EXIT_ENVIRONMENT if isinstance(exc, UnsuitableEnvironment) else EXIT_BAD_INPUT
    except BrokenPipeError:  # whoever read our output stopped reading (``| head``): not an error of ours
        _silence_stdout()
        return EXIT_OK
    except KeyboardInterrupt as exc:  # the text, where there is one, says what was stopped (a Ray connect)
        print(f"fuzzy-mujoco: interrupted{': ' + one_line(str(exc)) if str(exc) else ''}", file=sys.stderr)
        return EXIT_INTERRUPTED
    except Exception as exc:  # a bug: one line, the traceback only on request
        if os.environ.get("FUZZY_MUJOCO_DEBUG"):
            raise
        from fuzzy_mujoco.api.catalog import blame

        culprit = blame(exc)  # raised in a plugin's code: the plugin's fault, not ours
        if culprit is not None:
            print(f"fuzzy-mujoco: error: {culprit}", file=sys.stderr)
            return EXIT_BAD_INPUT
        print(
            f"fuzzy-mujoco: internal error: {exc.__class__.__name__}: {one_line(str(exc))[:300]} "
            "(rerun with FUZZY_MUJOCO_DEBUG=1 for the traceback, and please report it)",
            file=sys.stderr,
        )
        return EXIT_INTERNAL


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
