"""Command line: ``pathfollow-drake run``."""

import sys


def main(argv=None) -> int:
    print("pathfollow-drake: the closed-loop simulation is not available yet;"
          " the robot model and plant are (see README).")
    return 0


if __name__ == "__main__":
    sys.exit(main())
