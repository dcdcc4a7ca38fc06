"""``fuzzy-mujoco run``'s progress line on stderr: fraction, simulated time, ETA; notices before the bar."""

from __future__ import annotations

import io

from fuzzy_mujoco.cli.main import Progress, main


# 6. progress bar: fraction, simulated time, ETA; notices above it ---------------------------------------
def test_progress_line_shows_fraction_simulated_time_and_eta():
    clock = iter([10.0, 12.0, 14.0]).__next__
    stream = io.StringIO()
    p = Progress(True, 20.0, clock=clock, stream=stream)
    assert p.line(0.1) == "[###...........................]  10.0%  t = 2/20 s  ETA --"
    # 0.2 of the run in 2 s since the first update -> 10 s per run -> 0.7 left = 7 s
    assert p.line(0.3) == "[#########.....................]  30.0%  t = 6/20 s  ETA 7.0 s"
    p(0.5)  # 0.4 in 4 s -> 0.5 left = 5 s
    assert stream.getvalue() == "\r[###############...............]  50.0%  t = 10/20 s  ETA 5.0 s\033[K"


def test_notices_come_before_the_bar_on_stderr(tmp_path, monkeypatch, capsys):
    import fuzzy_mujoco.sim.engine as engine

    real = engine.run

    def with_notice(cfg, *, notice=None, progress=None, **kwargs):
        notice("compiling the kernels (once)")
        return real(cfg, progress=progress, **kwargs)

    monkeypatch.setattr(engine, "run", with_notice)
    # 2500 steps: the engine reports progress at its 2000-step chunk boundary
    assert main(["run", "--set", "sim.duration=2.5", "--set", "output.progress=on", "--out", str(tmp_path / "n")]) == 0
    err = capsys.readouterr().err
    assert err.startswith("fuzzy-mujoco: compiling the kernels (once)\n")
    assert "  80.0%  t = 2/2.5 s  ETA --" in err and err.index("compiling") < err.index("[")
