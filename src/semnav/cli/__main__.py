"""``python -m semnav.cli``: the ``semnav`` command (:func:`semnav.cli.main`)."""

from __future__ import annotations

import sys

from semnav.cli import main

if __name__ == "__main__":
    sys.exit(main())
