"""Error messages: every error the package reports to a user is one line."""

__all__ = ["one_line"]


def one_line(err) -> str:
    """The text of ``err`` (an exception or a string) on one line, whitespace collapsed."""
    return " ".join(str(err).split())
