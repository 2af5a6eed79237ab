"""Where the shipped data files (MJCF models, example programs) live.

In a wheel, ``models/`` is installed inside the package as ``twowheel_mj/models``; in a source
checkout (editable install) it is the repository's top-level ``models/``. One function finds both.
"""

from __future__ import annotations

from pathlib import Path

_PACKAGE_DIR = Path(__file__).resolve().parent.parent


def models_dir() -> Path:
    """The folder that holds ``twowheel.xml``, ``scene.xml`` and ``programs/``."""
    for candidate in (_PACKAGE_DIR / "models", _PACKAGE_DIR.parent / "models"):
        if (candidate / "scene.xml").is_file() or (candidate / "programs").is_dir():
            return candidate
    raise FileNotFoundError(
        f"twowheel-mj data folder 'models' not found beside {_PACKAGE_DIR}; reinstall the package"
    )


def programs_dir() -> Path:
    """The folder of the example segment programs (JSON)."""
    return models_dir() / "programs"
