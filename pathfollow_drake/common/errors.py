"""Errors and warnings as the package reports them to a user: every message is one line."""

__all__ = ["RunWarning", "one_line"]


class RunWarning(UserWarning):
    """Something in a run that is physically meaningless (the end-effector below the
    floor, a joint beyond its stop) or a path the robot cannot follow whole: one line,
    once per run."""


def one_line(err) -> str:
    """The text of ``err`` (an exception or a string) on one line, whitespace collapsed."""
    return " ".join(str(err).split())
