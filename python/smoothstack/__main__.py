"""``python -m smoothstack``: the ``smoothstack`` command line (see :mod:`smoothstack.cli`)."""

import sys

from .cli import main

sys.exit(main())
