"""habitat-lab tests: they run where habitat-lab is installed (``make test`` builds ``.venv-habitat`` for them).

habitat-sim is not on PyPI; when it is absent, the stand-ins of :mod:`tests.habitat.standins` take the
place of its compiled modules so that habitat-lab's Python code imports (test code only).
"""

from __future__ import annotations

import importlib.util

from tests.habitat.standins import install

HABITAT_LAB = importlib.util.find_spec("habitat") is not None
STANDINS = install() if HABITAT_LAB else False
