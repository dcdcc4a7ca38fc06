"""``python -m fuzzy_mujoco`` is the ``fuzzy-mujoco`` command."""

import sys

from fuzzy_mujoco.cli import main

sys.exit(main())
