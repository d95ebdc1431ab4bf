"""``python -m pathfollow_drake.cli``: the same as ``pathfollow-drake``."""

import sys

from .main import main

if __name__ == "__main__":  # not when a worker process imports the main module
    sys.exit(main())
