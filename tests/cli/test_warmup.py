"""``fuzzy-mujoco warmup`` fills numba's cache, so the next run of that chain only loads it."""

from __future__ import annotations

from fuzzy_mujoco.cli.main import main
from fuzzy_mujoco.cli.warmup import builtin_chains
from tests.support.cli import child_env, cli


def _cli(args, cache):
    env = child_env(NUMBA_CACHE_DIR=str(cache))
    return cli(*args, env=env)


def test_warmup_compiles_into_an_empty_cache_and_then_finds_it(tmp_path):
    cache = tmp_path / "nb"
    first = _cli(["warmup", "--controller", "pd", "--plant", "academic", "--jobs", "1"], cache)
    assert first.returncode == 0, first.stderr
    assert "controller 'pd' on plant 'academic': compiled" in first.stdout
    assert any(cache.rglob("*.nbi"))
    again = _cli(["warmup", "--controller", "pd", "--plant", "academic"], cache)
    assert "controller 'pd' on plant 'academic': cached" in again.stdout
    assert "1 already cached" in again.stdout


def test_every_builtin_pairing_and_paper_experiment_is_listed():
    labels = [label for label, _ in builtin_chains()]
    assert "controller 'nussbaum' on plant 'arm'" in labels and "controller 'smc' on plant 'academic'" in labels
    assert "paper/ex2_controller3" in labels and len(labels) == len(set(labels))


def test_an_unknown_controller_is_a_one_line_error(capsys):
    assert main(["warmup", "--controller", "nope"]) == 2
    err = capsys.readouterr().err
    assert "--controller 'nope'" in err and len(err.strip().splitlines()) == 1
