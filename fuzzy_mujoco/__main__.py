"""``python -m fuzzy_mujoco`` is the ``fuzzy-mujoco`` command."""

import sys

from .cli import main

sys.exit(main())
