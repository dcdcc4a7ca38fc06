"""``--profile``'s headline from a run's timing: the stepping apart from the fixed costs."""

from __future__ import annotations

from fuzzy_mujoco.io.result import RunResult


def profile_summary(result: RunResult) -> list[str]:
    """``--profile``'s headline: the per-step figure of the stepping alone, then each fixed cost apart
    (numba's cache load or compile, set-up, recording and metrics), from ``result.extra["timing"]``."""
    tm = result.extra.get("timing") or {}
    n = max(1, int(tm.get("steps") or result.metrics.get("n_steps", 0) or 1))
    kernel = float(tm.get("kernel_s", result.wall_time))
    lines = [
        f"engine {result.extra.get('engine', 'interpreted')}, {n} steps: {1e6 * kernel / n:.2f} us/step stepping "
        f"(the loop {kernel:.3f} s, CPU {1e6 * float(tm.get('kernel_cpu_s', kernel)) / n:.2f} us/step)"
    ]
    parts = [("numba cache load", "cache_load_s"), ("numba compile", "compile_s"), ("set-up", "setup_s"),
             ("recording, metrics, sinks", "sinks_and_progress_s"), ("series and final metrics", "series_and_metrics_s")]  # fmt: skip
    fixed = ", ".join(f"{name} {float(tm[k]):.3f} s" for name, k in parts if float(tm.get(k) or 0.0) > 0)
    lines.append(f"fixed costs: {fixed or 'none'}; whole run {result.wall_time:.3f} s after set-up")
    return lines
