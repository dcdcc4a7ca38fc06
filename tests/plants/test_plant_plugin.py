"""A plant plugin needs one file and one entry point, and a broken one is named at registration or start.

The shipped example (examples/custom_plant: a 3-link planar arm) is installed with pip into a temporary
directory; broken plants are written as tiny distributions (a module and a dist-info with its entry
point) on a temporary sys.path entry.
"""

from __future__ import annotations

import importlib
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from fuzzy_mujoco.config.loader import load_config
from fuzzy_mujoco.plants import plant as registry
from fuzzy_mujoco.plants.plant import REQUIRED, PlantError, available_plants, get_plant_class
from fuzzy_mujoco.sim.engine import run
from tests.support.cli import child_env, cli

ROOT = Path(__file__).resolve().parents[2]
EXAMPLE = ROOT / "examples" / "custom_plant"


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    target = tmp_path_factory.mktemp("plant_plugin")
    proc = subprocess.run([sys.executable, "-m", "pip", "install", "-q", "--no-deps", "--target", str(target),
                           str(EXAMPLE)], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    sys.path.insert(0, str(target))
    importlib.invalidate_caches()
    yield target
    sys.path.remove(str(target))
    for name in [m for m in sys.modules if m.startswith("fm_example_three_link")]:
        del sys.modules[name]
    registry._PLANTS.pop("example_three_link", None)


def test_no_file_of_this_package_names_the_plugin():
    # the package's own files, not numba's cache beside them (a compiled run of the plugin is cached there)
    files = [p for p in (ROOT / "fuzzy_mujoco").rglob("*") if p.is_file() and "__pycache__" not in p.parts]
    hits = [p for p in files if b"example_three_link" in p.read_bytes()]
    assert hits == []
    files = list((EXAMPLE / "src").rglob("*.py"))
    assert len(files) == 1  # one file
    assert (EXAMPLE / "pyproject.toml").read_text().count('= "fm_example_three_link:') == 1  # one entry point


def test_the_installed_plant_is_listed_and_runs_three_outputs(installed):
    assert "example_three_link" in available_plants()
    cls = get_plant_class("example_three_link")
    cfg = load_config(overrides=["plant.type=example_three_link", "controller.fuzzy.inputs=joint", "sim.duration=3"])
    assert cfg["sim"]["timestep"] == 1e-3 and len(cfg["reference"]["amplitude"]) == 3  # the plant's advice
    res = run(cfg)
    assert res.status == "completed" and res.series["u"].shape[1] == 3
    assert res.extra["engine"] == "compiled"
    for ctrl in ("computed_torque", "smc"):  # KNOWN_MODEL mj_inverse: the baselines ask the plant
        c = load_config(overrides=["plant.type=example_three_link", f"controller.type={ctrl}", "sim.duration=2",
                                   "disturbance.type=none"])
        r = run(c, engine="interpreted")
        assert r.status == "completed" and np.abs(r.series["e"][-200:]).max() < 0.02, ctrl
    from fuzzy_mujoco.viz.plot_text import experiment_name, plant_units

    assert experiment_name(cfg).startswith(cls.EXPERIMENT) and plant_units("example_three_link", 3)[1] == ["N·m"] * 3
    env = child_env(installed)
    out = cli("plants", env=env, timeout=120)
    assert out.returncode == 0 and "example_three_link" in out.stdout and "p = 3" in out.stdout


def _dist(root: Path, name: str, module: str, source: str) -> None:
    (root / f"{module}.py").write_text(source)
    info = root / f"{module}-0.1.dist-info"
    info.mkdir()
    (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {module}\nVersion: 0.1\n")
    (info / "entry_points.txt").write_text(f"[fuzzy_mujoco.plants]\n{name} = {module}:P\n")


BASE = '''
import numpy as np, mujoco
from fuzzy_mujoco.plants import Plant
from fuzzy_mujoco.plants.arm import ArmPlant
'''


@pytest.fixture()
def broken(tmp_path):
    _dist(tmp_path, "bp_missing", "bp_missing", BASE + "class P(Plant):\n    name = 'bp_missing'\n    P = 2\n")
    _dist(tmp_path, "bp_import", "bp_import", "import no_such_module_here\n")
    _dist(tmp_path, "bp_gain", "bp_gain", BASE + (
        "class P(ArmPlant):\n    name = 'bp_gain'\n    def gain_matrix(self, x):\n        return np.zeros(3)\n"))
    sys.path.insert(0, str(tmp_path))
    importlib.invalidate_caches()
    yield
    sys.path.remove(str(tmp_path))
    for n in ("bp_missing", "bp_import", "bp_gain"):
        sys.modules.pop(n, None)
        registry._PLANTS.pop(n, None)


def test_a_plant_missing_attributes_is_refused_listing_them(broken):
    with pytest.raises(PlantError) as err:
        get_plant_class("bp_missing")
    msg = str(err.value)
    assert "bp_missing" in msg and "STATE_NAMES" in msg and all(r.split(" ")[0] in msg for r in REQUIRED[:6])
    assert "\n" not in msg


def test_an_entry_point_that_does_not_load_names_itself_and_its_package(broken):
    with pytest.raises(PlantError) as err:
        get_plant_class("bp_import")
    assert "bp_import" in str(err.value) and "ModuleNotFoundError" in str(err.value)
    from fuzzy_mujoco.cli.plants import plant_lines

    line = next(ln for ln in plant_lines() if ln.startswith("bp_import"))
    assert "NOT LOADED" in line and "no_such_module_here" in line


def test_a_bug_in_gain_matrix_stops_the_run_at_the_start(broken, tmp_path):
    cfg = load_config(overrides=["plant.type=bp_gain", "sim.duration=60"])
    with pytest.raises(PlantError) as err:
        run(cfg)
    assert "bp_gain" in str(err.value) and "gain_matrix(x0)" in str(err.value) and "(2, 2)" in str(err.value)
