"""Mutation score of the maths, the controllers, the plants, the chain, the sweeps and their results, per module.

    python scripts/mutation_score.py                       # every module, 30 min budget, table on stdout
    python scripts/mutation_score.py --budget 2900 --json /tmp/mutation.json | tee docs/mutation_all.txt
    python scripts/mutation_score.py --budget 600 --only paper/  --json mutation.json
    python scripts/mutation_score.py --retest docs/mutation_all.txt   # each survivor alone: which test kills it
    python scripts/mutation_score.py --budget 0 --floor 0             # clean runs only: every subset passes?

How: mutmut 3's mutation operators (``mutmut.mutation.mutators``: numbers, names, operators, comparisons,
assignments, call arguments, strings, ...) applied one at a time to a whole file, mutmut 2 style. mutmut 3's
own runner cannot be used here: it rewrites each function into a trampoline and skips every decorated
function (``file_mutation.py``: "ignore decorated functions"), which is every ``@helper``/``@stage`` of this
package, i.e. all its maths. So this script keeps mutmut's operators and replaces only the runner:

- each mutant is written over its file in a shadow copy of the package (the worktree is never touched);
- the tests run with ``NUMBA_DISABLE_JIT=1`` (``fuzzy_mujoco/jit.py`` honours it), so a mutant runs as
  plain Python and nothing is recompiled;
- heavy imports (numpy, mujoco, numba, pytest, hypothesis) are done once; each mutant runs in a forked
  child that imports ``fuzzy_mujoco`` from the shadow copy and runs that module's fast test subset
  (``-x``: the first failure kills the mutant);
- a mutant that does not compile is not counted; one that runs past 3x the clean time (+20 s) is killed.

Budget by mutants: every module's subset runs clean first (its time is the cost of one mutant), then each
module runs the same number of sampled mutants (seeded, the same sample every run), the largest number
whose estimated time fits the budget, capped by the module's own count and never fewer than ``--floor``
(so a module whose clean run is slow is still scored); the plan is redone after each module from the time
left and the measured cost of a mutant. The score is killed / (killed + survived) over the mutants run,
and ``--json`` writes it with every survivor (line and the mutated code). The survivors are judged in
docs/mutation_survivors.md.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import random
import shutil
import signal
import sys
import tempfile
import time
from collections.abc import Callable
from functools import partial
from pathlib import Path

os.environ["NUMBA_DISABLE_JIT"] = "1"  # before numba is imported, here or in a child
sys.dont_write_bytecode = True  # a mutant of the same size in the same second must not reuse a stale .pyc

ROOT = Path(__file__).resolve().parents[1]
MIN_MUTANTS = 5  # every module scored runs at least this many mutants (or all it has), whatever the budget
T = "tests/"
SHARED_SCALE = T + "sim/test_chain.py::test_shared_scale_equals_dense_pi_law"
# the declared keys' defaults, docs and units: each has a doc, and docs/config.md is the table they generate
KEY_DOCS = [
    T + "config/test_schema.py::test_every_resolved_key_is_in_the_table_with_a_doc",
    T + "config/test_schema.py::test_readme_key_table_is_the_generated_one",
]
# The hand-written anchors and the mutant-killing tests, by node id in the files of what they test
ANCHORS = [
    T + "paper/test_adaptation_law.py::test_eq42_integrand_uses_abs_S_in_the_e_modification",
    T + "paper/test_adaptation_law.py::test_remark3_theta_uses_abs_S_in_c",
    T + "paper/test_shared_scale_pi.py::test_shared_scale_pi_step_by_hand_with_negative_S",
    T + "sim/test_references.py::test_square_wave_phase_is_added_closed_form",
    T + "sim/test_references.py::test_disturbance_stages_phase_is_added_closed_form",
    T + "sim/test_references.py::test_sinusoid_disturbance_phase_closed_form",
    T + "plants/test_arm.py::test_rk4_holds_u_constant_across_its_substeps",
    T + "controllers/test_direct.py::test_controller1_torque_is_eq39_by_hand",
]
KILLS = [
    T + "paper/test_robust_terms.py",
    T + "paper/test_fuzzy_basis.py::test_two_fuzzy_sets_are_a_valid_universe",
    T + "paper/test_fuzzy_basis.py::test_many_sets_take_the_bisection_path_and_match_the_closed_form",
    T + "paper/test_fuzzy_basis.py::test_too_wide_a_universe_says_how_to_fix_it",
    T + "paper/test_shared_scale_pi.py::test_running_q_is_recomputed_exactly_every_RECOMPUTE_EVERY_updates",
    T + "paper/test_nussbaum_functions.py::test_nussbaum_value_dispatches_every_code_to_its_function",
    T + "controllers/test_indirect_nussbaum.py::test_controller3_on_the_arm_defaults_to_its_recommended_step",
    T + "plants/test_arm.py::test_arm_plant_from_config_is_eq76_with_its_params",
    T + "plants/test_academic.py::test_academic_F_accepts_any_shape_of_four_numbers",
    T + "controllers/test_pd.py",
    T + "controllers/test_direct.py::test_fuzzy_controller_positive_keys_refuse_zero",
    T + "controllers/test_direct.py::test_fuzzy_controllers_default_to_a_1_ms_step",
    T + "paper/test_decomposition.py::test_an_integer_matrix_decomposes_like_its_float_copy",
    T + "paper/test_decomposition.py::test_zero_and_singular_matrices_cite_lemma_2",
    T + "paper/test_decomposition.py::test_decomposition_errors_name_the_function",
    T + "sim/test_actuators.py::test_clip_actuator_closed_form",
    T + "sim/test_actuators.py::test_a_run_with_a_torque_limit_records_u_clipped_and_u_cmd",
]
# Fast subsets: under NUMBA_DISABLE_JIT a closed-loop run is ~100x slower, so the long convergence runs
# (test_controller3_converges_on_example1, ..._finds_the_reversed_direction: 35 s and 18 s) are left out.
# (test_table1_choices_3_and_4_are_told_apart_by_a_run, a closed-loop run, came into the controllers' file from
# the planted-bug tests, which were in no subset: left out so the subsets stay what they were)
NAMED_TUPLES = T + "sim/test_chain_named_tuples.py"  # a type name that is not its attribute: numba's cache misses
NOT_SLOW = ["-k", "not converges_on_example1 and not finds_the_reversed_direction and not told_apart_by_a_run"]
CONTROLLER_TESTS = [
    T + "controllers/test_indirect_nussbaum.py",
    T + "paper/test_filtered_error.py",
    T + "controllers/test_direct.py::test_controller1_torque_is_eq39_by_hand",
    *KILLS,
    T + "controllers/test_pd_law.py",
    T + "controllers/test_fuzzy_defaults_by_hand.py",
    T + "controllers/test_zbar_modes.py",
    T + "controllers/test_zeta_rate.py",
    T + "controllers/test_zeta_leakage_run.py",
    T + "controllers/test_fuzzy_sections.py",  # the user's fuzzy universes and zeta modification reach the build
    T + "controllers/test_fuzzy_q_count.py",
    NAMED_TUPLES,
    *KEY_DOCS,
    *NOT_SLOW,
]


def _without(tests: list[str], *names: str) -> list[str]:
    """``tests`` with the closed-loop runs named by ``names`` left out too (a module they do not exercise
    need not pay for them: each is 6-16 s interpreted, and a surviving mutant pays every test of its subset)."""
    head, expr = tests[: tests.index("-k")], tests[tests.index("-k") + 1]
    return [*head, "-k", " and ".join([expr, *(f"not {n}" for n in names)])]


# PD: its own law and defaults, and the generated key table (the closed-loop fuzzy runs never reach it)
PD_TESTS = [T + "controllers/test_pd.py", T + "controllers/test_pd_law.py", NAMED_TUPLES, *KEY_DOCS]
PLANT_TESTS = [
    T + "plants/test_arm.py",
    T + "plants/test_academic.py",
    *ANCHORS,
    *KILLS,
    T + "plants/test_declarations.py",
    T + "plants/test_unmodelled_support.py",
    T + "plants/test_arm_integrator.py",
    T + "plants/test_academic_asset.py",
    T + "plants/test_builtin_plants_checks.py",
    NAMED_TUPLES,
    *KEY_DOCS,
]
CHAIN_TESTS = [
    T + "sim/test_chain.py::test_divergence_messages_agree_with_the_record",
    T + "sim/test_chain.py::test_nussbaum_divergence_messages_follow_from_N3",
    T + "sim/test_chain.py::test_the_controller_object_holds_the_final_adaptive_state",
    T + "sim/test_actuators.py::test_clip_actuator_closed_form",
    T + "sim/test_actuators.py::test_a_run_with_a_torque_limit_records_u_clipped_and_u_cmd",
    T + "controllers/test_indirect_nussbaum.py",
    T + "paper/test_filtered_error.py",
    T + "sim/test_chain_sensor_stage.py",
    T + "sim/test_chain.py::test_the_controller_state_advances_by_the_updates_length_once_per_update",
    T + "sim/test_events.py",  # the events stage (apply_events) and the event step
    T + "sim/test_wiring.py",  # the controller period's update and advance steps
    T + "sim/test_chain_period.py",  # periods of 2 and 3 steps, the t a torque gets, the sensed-error columns
    T + "sim/test_chain_loops.py",  # one loop per stage set, its draws_from, stabilise once, mj_step_loop
    T + "sim/test_chain_bound.py",  # a divergence bound under 1
    NAMED_TUPLES,
    *NOT_SLOW,
]
# The sweep and results modules: unit tests of the table's rules, and sweeps of a few 0.05 s runs
# (interpreted: ~0.1 s each). Left out: the signal-and-resume runs of test_sweep_run (~100 s each
# interpreted), the Ray tests (a Ray start per mutant), the CLI subprocesses and the peak-memory runs.
RUN, CRASH = T + "study/test_sweep_run.py::", T + "study/test_sweep_crash.py::"
RULES = T + "study/test_table_rules.py"
SPEC_ERRORS, RESUME_TABLE = T + "study/test_spec_errors.py", T + "study/test_resume_table.py"
SPEC_RULES, EXPAND_PLAN = T + "study/test_spec_rules.py", T + "study/test_expand_plan.py"
SPEC_TESTS = [T + "study/test_spec.py", RULES, SPEC_ERRORS, SPEC_RULES, EXPAND_PLAN, "-k", "not the_cli_reports"]
RESUME_TESTS = [RULES, RESUME_TABLE, T + "study/test_resume.py", T + "study/test_results_resume_rules.py"]
RESUME_TESTS += [T + "study/test_results_resume_memory.py"]
RESULTS_TESTS = [
    RULES,
    RESUME_TABLE,
    T + "study/test_resume.py",
    RUN + "test_the_table_has_one_row_per_run_with_the_documented_columns",
    RUN + "test_a_diverging_run_is_a_row_and_the_sweep_goes_on",
    RUN + "test_load_sweep_and_parquet_hold_the_csv",
    RUN + "test_a_symlink_planted_as_the_table_is_refused",
    T + "study/test_results_file.py",
]
POOL_TESTS = [
    T + "study/test_crash_reason.py",
    CRASH + "test_work_requeues_the_rest_of_a_batch_and_retries_the_crashed_run_alone_last",
    CRASH + "test_a_run_that_kills_its_worker_is_a_failed_row_and_the_sweep_finishes",
    CRASH + "test_a_worker_that_dies_once_is_replaced_and_the_run_completes",
    T + "study/test_pool_workers.py",
    T + "study/test_sweep_pooled_check.py",
    T + "study/test_pool_shares.py",
    T + "study/test_pool_check_stop.py",
]
FLAT = T + "io/test_flat_memory.py::"
METRICS_TESTS = [
    T + "io/test_metrics_window.py",
    T + "io/test_metrics_verdict.py",
    FLAT + "test_online_metrics_are_the_whole_series_metrics_whatever_the_chunks",
    FLAT + "test_a_run_stopped_before_the_tail_window_has_its_last_row_as_tail",
    FLAT + "test_a_run_stopped_inside_the_tail_window_keeps_the_planned_window",
    T + "io/test_metrics_figures.py",
    "-k",
    "not the_cli_fm_run_and_a_sweep and not keeps_mujoco_s_warnings",
]
RESULT_TESTS = [
    T + "io/test_result_frame.py",
    T + "api/test_running.py",
    T + "io/test_run_folder.py",
    T + "io/test_result_plot_frame.py",
    "-k",
    "not import_is_cheap",
]

MODULES: dict[str, list[str]] = {
    # the paper's maths (goal >= 92%)
    "paper/fuzzy_basis.py": [
        T + "paper/test_fuzzy_basis.py",
        *KILLS,
        SHARED_SCALE,
        T + "paper/test_universe_bounds.py",
        T + "paper/test_universe_direct.py",
    ],
    "paper/adaptation_law.py": [T + "paper/test_adaptation_law.py", *ANCHORS, *KILLS, SHARED_SCALE, NAMED_TUPLES],
    "paper/robust_terms.py": [T + "paper/test_adaptation_law.py", *KILLS],
    "paper/nussbaum_functions.py": [T + "paper/test_nussbaum_functions.py", *KILLS],
    "paper/decomposition.py": [T + "paper/test_decomposition.py", T + "paper/test_minor_tolerance.py", *KILLS],
    # split from fuzzy_basis (the compiled core) and the plants (eq. 76, eq. 79) in this work
    "paper/rule_base.py": [T + "paper/test_fuzzy_basis.py", *KILLS, SHARED_SCALE],
    "paper/arm_eq76.py": [T + "paper/test_arm_eq76.py", T + "plants/test_declarations.py"],
    "paper/academic_eq79.py": [T + "paper/test_arm_eq76.py", T + "plants/test_declarations.py"],
    # the controllers, the plants, the chain (goal >= 88%)
    "controllers/fuzzy_terms.py": _without(CONTROLLER_TESTS, "on_the_academic_plant_stays_bounded", "zeta_advances"),
    "controllers/direct.py": _without(CONTROLLER_TESTS, "on_the_academic_plant_stays_bounded", "zeta_advances"),
    "controllers/indirect.py": _without(CONTROLLER_TESTS, "zeta_advances"),
    "controllers/nussbaum.py": _without(CONTROLLER_TESTS, "on_the_academic_plant_stays_bounded", "zbar_x_is"),
    "controllers/pd.py": PD_TESTS,
    "plants/arm.py": PLANT_TESTS,
    "plants/academic.py": PLANT_TESTS,
    "sim/chain.py": CHAIN_TESTS,
    # the sweeps and their results (goal >= 85%)
    "study/spec.py": SPEC_TESTS,
    "study/expand.py": [*SPEC_TESTS[:-2], T + "study/test_sweep_fast.py", *SPEC_TESTS[-2:]],
    "study/resume.py": RESUME_TESTS,
    "study/results.py": RESULTS_TESTS,
    "study/pool.py": POOL_TESTS,
    "io/metrics.py": METRICS_TESTS,
    "io/result.py": RESULT_TESTS,
}
# issue 20's targets, by group of modules (a module belongs to the first group whose prefix it starts with)
GROUPS: dict[str, tuple[tuple[str, ...], float]] = {
    "paper maths": (("paper/",), 0.92),
    "chain and controllers": (("controllers/", "plants/", "sim/"), 0.88),
    "sweeps and results": (("study/", "io/"), 0.85),
}


def _patch_numba() -> None:
    """Plain ``@njit`` functions (outside fuzzy_mujoco.jit) get ``py_func`` too under NUMBA_DISABLE_JIT."""
    import numba

    def plain(*args, **kwargs):
        def deco(fn):
            fn.py_func = fn
            return fn

        if len(args) == 1 and callable(args[0]) and not kwargs:
            return deco(args[0])
        return deco

    numba.njit = numba.jit = plain  # type: ignore[assignment]


def mutants(source: str, only: set[str] | None = None) -> list[tuple[int, str, Callable[[], str]]]:
    """(line, original snippet, a function building the mutated file) for every mutation mutmut 3's operators
    make in ``source`` (with ``only``: for the mutations whose snippet is in it).

    A mutated file is built only when it is run: writing out a whole module per mutant is ~50 ms, so building
    every file of a module of 700 mutants up front (to count them) took half a minute of the budget."""
    import libcst as cst
    from libcst.metadata import MetadataWrapper, PositionProvider
    from mutmut.mutation.file_mutation import NEVER_MUTATE_FUNCTION_NAMES, MutationVisitor, deep_replace
    from mutmut.mutation.mutators import mutation_operators
    from mutmut.mutation.pragma_handling import IgnoredCode, PragmaVisitor

    class FileLevel(MutationVisitor):
        """mutmut's visitor, except that decorated functions are mutated (no trampoline is needed for a
        file-level mutant) and docstrings are left alone (they are not behaviour)."""

        def _skip_node_and_children(self, node):
            if isinstance(node, cst.Expr) and isinstance(node.value, (cst.SimpleString, cst.ConcatenatedString)):
                return True
            if isinstance(node, cst.FunctionDef) and node.decorators:
                return node.name.value in NEVER_MUTATE_FUNCTION_NAMES
            return super()._skip_node_and_children(node)

    import mutmut.configuration as mutmut_config

    # mutmut >= 3.10 asks its config which operators to use, and the config guesses the package from the
    # working folder's name (a worktree named otherwise fails); the package is fuzzy_mujoco whatever the folder
    if hasattr(mutmut_config, "_guess_source_paths"):
        mutmut_config._guess_source_paths = lambda: ["fuzzy_mujoco"]
    module = cst.parse_module(source)
    wrapper = MetadataWrapper(module)
    pragmas = PragmaVisitor("source")  # ``# pragma: no mutate`` is honoured, as by mutmut
    wrapper.visit(pragmas)
    visitor = FileLevel(mutation_operators, IgnoredCode(pragmas.no_mutate_lines, pragmas.ignore_node_lines, set()))
    module = wrapper.visit(visitor)
    positions = wrapper.resolve(PositionProvider)
    out = []
    for m in visitor.mutations:
        pos = positions.get(m.original_node)
        line = pos.start.line if pos else 0
        snippet = (
            module.code_for_node(m.original_node).strip().splitlines()[0][:80]
            + "  ->  "
            + module.code_for_node(m.mutated_node).strip().splitlines()[0][:80]
        )
        if only is not None and snippet not in only:
            continue
        out.append((line, snippet, partial(_mutated_code, deep_replace, module, m.original_node, m.mutated_node)))
    return out


def _mutated_code(deep_replace, module, original, mutated) -> str:
    return deep_replace(module, original, mutated).code


def _run_child(shadow: Path, tests: list[str], timeout: float, report: Path | None = None) -> tuple[str, float]:
    """Run ``tests`` against the shadow package in a forked child: 'killed', 'survived' or 'timeout'.

    With ``report``, pytest's output (with the failed test's id) goes to that file instead of nowhere.
    """
    t0 = time.monotonic()
    pid = os.fork()
    if pid == 0:  # the child: import fuzzy_mujoco from the shadow copy, run pytest, exit with its code
        try:
            _die_with_parent()
            os.chdir(tempfile.mkdtemp(prefix="mut-cwd-", dir=shadow))  # removed with the shadow
            out = os.open(str(report) if report else os.devnull, os.O_WRONLY | os.O_CREAT | os.O_TRUNC)
            os.dup2(out, 1)
            os.dup2(out, 2)
            sys.path.insert(0, str(shadow))
            os.environ["PYTHONPATH"] = str(shadow)
            import pytest

            # imported now, from the shadow: pytest puts the repository first on sys.path when it imports the
            # tests package (tests/__init__.py), and the checkout's fuzzy_mujoco must not win there
            import fuzzy_mujoco  # noqa: F401

            code = pytest.main(
                [
                    "-x",
                    "-q",
                    "-rf",
                    "-p",
                    "no:cacheprovider",
                    "-p",
                    "no:randomly",
                    "-n",
                    "0",
                    f"--rootdir={ROOT}",
                    "-c",
                    str(ROOT / "pyproject.toml"),
                    "-o",
                    "addopts=",
                    *[str(ROOT / t) if t.startswith(T) else t for t in tests],
                ]
            )
            os._exit(int(code))
        except BaseException:  # noqa: BLE001 - any failure of the child is a killed mutant
            os._exit(99)
    deadline = t0 + timeout
    try:
        while True:
            done, status = os.waitpid(pid, os.WNOHANG)
            if done:
                code = os.waitstatus_to_exitcode(status)
                return ("survived" if code == 0 else "killed"), time.monotonic() - t0
            if time.monotonic() > deadline:
                os.kill(pid, signal.SIGKILL)
                os.waitpid(pid, 0)
                return "timeout", time.monotonic() - t0
            time.sleep(0.02)
    except BaseException:  # Ctrl-C or SIGTERM of this script: the child goes too (then the shadow is removed)
        os.kill(pid, signal.SIGKILL)
        os.waitpid(pid, 0)
        raise


def _die_with_parent() -> None:
    """Linux: the child is killed if this script dies without a word (SIGKILL), not left running pytest."""
    if sys.platform.startswith("linux"):
        import ctypes

        ctypes.CDLL(None, use_errno=True).prctl(1, signal.SIGKILL)  # PR_SET_PDEATHSIG


def _check_shadow(shadow: Path) -> None:
    pid = os.fork()
    if pid == 0:
        _die_with_parent()
        sys.path.insert(0, str(shadow))
        import fuzzy_mujoco

        os._exit(0 if Path(fuzzy_mujoco.__file__).resolve().is_relative_to(shadow.resolve()) else 3)
    _, status = os.waitpid(pid, 0)
    if os.waitstatus_to_exitcode(status) != 0:
        raise SystemExit(f"mutation_score: the shadow copy {shadow} is not the fuzzy_mujoco the child imports")


def score_module(
    shadow: Path,
    rel: str,
    tests: list[str],
    count: int,
    t_clean: float,
    seed: int,
    cap_s: float = math.inf,
    floor: int = MIN_MUTANTS,
    allm: list | None = None,
    log=print,
) -> dict:
    """Run ``count`` sampled mutants of ``rel`` (seeded: the same sample every run) against ``tests``.

    ``t_clean`` is the subset's clean time (the timeout of a mutant is 3x it + 20 s). After ``cap_s`` seconds
    no further mutant starts (a guard against a module much slower than planned; the floor is run anyway)."""
    path = shadow / "fuzzy_mujoco" / rel
    original = path.read_text()
    timeout = 3.0 * t_clean + 20.0  # generous: a slow machine must not turn a survivor into a "timeout" kill
    allm = mutants(original) if allm is None else allm
    order = list(range(len(allm)))
    random.Random(f"{seed}:{rel}").shuffle(order)
    res = {
        "module": rel,
        "tests": tests,
        "mutants_total": len(allm),
        "planned": count,
        "killed": 0,
        "survived": 0,
        "timeout": 0,
        "invalid": 0,
        "survivors": [],
        "clean_test_s": round(t_clean, 2),
    }
    t0 = time.monotonic()
    try:
        for i in order:
            done = res["killed"] + res["survived"] + res["timeout"]
            if done >= count or (done >= floor and time.monotonic() - t0 > cap_s):
                break
            line, snippet, build = allm[i]
            code = build()
            try:
                compile(code, str(path), "exec")
            except SyntaxError:
                res["invalid"] += 1
                continue
            path.write_text(code)
            outcome, _ = _run_child(shadow, tests, timeout)
            res["killed" if outcome == "killed" else outcome] += 1
            if outcome == "survived":
                res["survivors"].append({"line": line, "mutation": snippet})
                log(f"  survived  {rel}:{line}  {snippet}")
    finally:
        path.write_text(original)
    run = res["killed"] + res["survived"] + res["timeout"]
    res["tested"] = run
    res["elapsed_s"] = round(time.monotonic() - t0, 1)
    res["score"] = round((res["killed"] + res["timeout"]) / run, 4) if run else None
    log(
        f"{rel:32s} {res['score'] if run else float('nan'):7.1%}  killed {res['killed'] + res['timeout']:4d}"
        f" / {run:4d} run  ({len(allm)} mutants, tests {t_clean:.1f} s)"
    )
    return res


def share_mutants(cost: dict[str, float], total: dict[str, int], budget: float, floor: int) -> dict[str, int]:
    """How many mutants each module runs: one number n for all (budget by mutants, not by time, so a module
    whose tests are slow is sampled as much as a quick one), capped by each module's own count, the largest
    n whose estimated time sum(min(n, total) * cost) fits ``budget``; never fewer than ``floor`` (or all the
    module has). A module with fewer mutants than n leaves its time to the others."""

    def need(n: int) -> float:
        return sum(min(n, total[m]) * cost[m] for m in cost)

    lo, hi = 0, max(total.values(), default=0)
    while lo < hi:
        mid = (lo + hi + 1) // 2
        if need(mid) <= budget:
            lo = mid
        else:
            hi = mid - 1
    return {m: min(total[m], max(lo, floor)) for m in cost}


def retest(shadow: Path, listing: Path, log=print) -> list[dict]:
    """Run each survivor listed in ``listing`` (this script's output) again, alone, against its module's subset.

    A survivor is found again by its mutated code (its line may have moved); the first failing test that
    kills it is named. Returns one dict per survivor: module, line, mutation, outcome, killed_by.
    """
    import re

    listed = [m.groups() for m in re.finditer(r"^\s+survived\s+(\S+?):(\d+)\s+(.*)$", listing.read_text(), re.M)]
    cache: dict[str, list[tuple[int, str, str]]] = {}
    out = []
    for rel, line, snippet in listed:
        path = shadow / "fuzzy_mujoco" / rel
        original = path.read_text()
        wanted = {s for r, _, s in listed if r == rel}
        found = (
            [m for m in cache.setdefault(rel, mutants(original, wanted)) if m[1] == snippet] if rel in MODULES else []
        )
        row = {"module": rel, "line": int(line), "mutation": snippet, "outcome": "not found", "killed_by": ""}
        if found:
            row["line"], _, build = min(found, key=lambda m: abs(m[0] - int(line)))
            code = build()
            path.write_text(code)
            report = shadow / "report.txt"
            try:
                row["outcome"], _ = _run_child(shadow, MODULES[rel], 600.0, report)
            finally:
                path.write_text(original)
            failed = [
                ln.split(" ")[1] for ln in report.read_text(errors="replace").splitlines() if ln.startswith("FAILED ")
            ]
            # pytest names it relative to the child's working folder (inside the shadow): from tests/ on
            row["killed_by"] = failed[0][failed[0].find(T) :] if failed and T in failed[0] else "".join(failed[:1])
        out.append(row)
        log(f"  {row['outcome']:9s} {rel}:{row['line']}  {snippet}  {row['killed_by']}")
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--budget", type=float, default=1800.0, help="seconds for all modules together (default 1800)")
    ap.add_argument("--only", default="", help="comma-separated prefixes of modules (e.g. paper/,plants/arm.py)")
    ap.add_argument("--seed", type=int, default=0, help="seed of the mutant sample (default 0)")
    ap.add_argument(
        "--floor",
        type=int,
        default=MIN_MUTANTS,
        help=f"mutants every module runs at least, whatever the budget (default {MIN_MUTANTS})",
    )
    ap.add_argument("--json", metavar="PATH", help="write the scores and survivors as JSON")
    ap.add_argument("--retest", metavar="LISTING", help="run each survivor of an earlier output again (no sampling)")
    a = ap.parse_args(argv)
    signal.signal(signal.SIGTERM, lambda *_: sys.exit(143))  # unwinds: file restored, child killed, shadow removed
    sys.stdout.reconfigure(line_buffering=True)  # type: ignore[union-attr] - each line seen as it comes (a pipe)
    mods = {m: t for m, t in MODULES.items() if not a.only or any(m.startswith(p) for p in a.only.split(","))}
    if not mods:
        ap.error(f"--only {a.only!r} matches none of {', '.join(MODULES)}")
    _patch_numba()
    import hypothesis  # noqa: F401 - imported once here, inherited by every forked child
    import mujoco  # noqa: F401
    import numpy  # noqa: F401
    import pytest  # noqa: F401

    with tempfile.TemporaryDirectory(prefix="mut-shadow-") as tmp:
        shadow = Path(tmp)
        shutil.copytree(
            ROOT / "fuzzy_mujoco", shadow / "fuzzy_mujoco", symlinks=True, ignore=shutil.ignore_patterns("__pycache__")
        )
        _check_shadow(shadow)
        if a.retest:
            rows = retest(shadow, Path(a.retest))
            if a.json:
                Path(a.json).write_text(json.dumps(rows, indent=1, ensure_ascii=False))
            return 0
        results, t_start = [], time.monotonic()
        # 1. every module's clean run first (a module whose subset fails is reported, not scored), and its
        # number of mutants; modules that share a subset share its clean run
        clean: dict[tuple[str, ...], tuple[str, float]] = {}
        t_clean, total, all_mutants = {}, {}, {}
        for rel, tests in mods.items():
            if tuple(tests) not in clean:
                clean[tuple(tests)] = _run_child(shadow, tests, 600.0)
            outcome, t_clean[rel] = clean[tuple(tests)]
            if outcome != "survived":
                results.append({"module": rel, "error": "the test subset fails on the unmutated code", "tests": tests})
                continue
            all_mutants[rel] = mutants((shadow / "fuzzy_mujoco" / rel).read_text())
            total[rel] = len(all_mutants[rel])
        print(f"clean runs: {sum(t for _, t in clean.values()):.0f} s for {len(clean)} subsets", flush=True)
        # 2. the modules in turn; the sample of those left is planned again after each, from the time left and
        # the measured cost of a mutant against its clean time (a killed mutant stops at its first failure)
        ratio_num = ratio_den = 0.0
        todo = [m for m in mods if m in total]
        for k, rel in enumerate(todo):
            ratio = min(1.5, max(0.2, ratio_num / ratio_den)) if ratio_den else 1.0
            left = todo[k:]
            cost = {m: max(0.05, t_clean[m] * ratio) for m in left}
            plan = share_mutants(cost, {m: total[m] for m in left}, a.budget - (time.monotonic() - t_start), a.floor)
            res = score_module(
                shadow,
                rel,
                mods[rel],
                plan[rel],
                t_clean[rel],
                a.seed,
                cap_s=2.0 * plan[rel] * cost[rel] + 10.0,
                floor=a.floor,
                allm=all_mutants.pop(rel),
            )
            results.append(res)
            ratio_num += res["elapsed_s"]
            ratio_den += t_clean[rel] * max(1, res["tested"])
    ok = [r for r in results if r.get("tested")]

    def total(rs):
        k = sum(r["killed"] + r["timeout"] for r in rs)
        n = sum(r["tested"] for r in rs)
        return round(k / n, 4) if n else None

    groups = {
        name: total([r for r in ok if r["module"].startswith(prefixes)]) for name, (prefixes, _) in GROUPS.items()
    }
    summary = {
        "paper": groups["paper maths"],
        "groups": groups,
        "overall": total(ok),
        "budget_s": a.budget,
        "elapsed_s": round(time.monotonic() - t_start, 1),
        "seed": a.seed,
    }
    for name, (_, goal) in GROUPS.items():
        if groups[name] is not None:
            verdict = "met" if groups[name] >= goal else "not met"
            print(f"{name:24s} {groups[name]:6.1%}   (target >= {goal:.0%}: {verdict})")
    for r in ok:
        goal = next(g for prefixes, g in GROUPS.values() if r["module"].startswith(prefixes))
        if r["score"] < goal:
            print(f"  below its group's target: {r['module']} {r['score']:.1%} < {goal:.0%}")
    print(f"overall {summary['overall']:.1%}   ({summary['elapsed_s']:.0f} s)" if ok else "no mutant was run")
    for r in results:
        if "error" in r:
            print(f"  ERROR {r['module']}: {r['error']}")
    if a.json:
        Path(a.json).write_text(json.dumps({"summary": summary, "modules": results}, indent=1, ensure_ascii=False))
    return 0 if all("error" not in r for r in results) else 1


if __name__ == "__main__":
    raise SystemExit(main())
