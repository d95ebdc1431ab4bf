"""``python -m pathfollow_drake.cli``: the same as ``pathfollow-drake``."""

import sys

from .main import main

sys.exit(main())
