"""Find the packaged MJCF assets and configs, installed or from a source checkout."""

from __future__ import annotations

from pathlib import Path

from fuzzy_mujoco.errors import AssetError

_PACKAGE_DIR = Path(__file__).resolve().parent


def _candidates(kind: str) -> list[Path]:
    # A wheel carries assets/ and configs/ inside the package (hatch force-include);
    # a source checkout or an editable install has them at the repository root.
    return [_PACKAGE_DIR / kind, _PACKAGE_DIR.parent / kind]


def resource_path(kind: str, name: str) -> Path:
    """Path of ``name`` under the packaged ``kind`` folder (``assets`` or ``configs``).

    Raises
    ------
    AssetError
        If no installed or checked-out copy exists.
    """
    for root in _candidates(kind):
        path = root / name
        if path.is_file():
            return path
    raise AssetError(f"{kind}/{name}: not found in the installed package or the source tree")


def asset_path(name: str) -> Path:
    """Path of an MJCF asset, e.g. ``asset_path("two_link_arm.xml")``."""
    return resource_path("assets", name)


def config_path(name: str) -> Path:
    """Path of a packaged experiment config, e.g. ``config_path("paper/ex1_controller1.yaml")``."""
    return resource_path("configs", name)
