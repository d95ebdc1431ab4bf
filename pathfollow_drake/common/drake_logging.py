"""Drake's log messages that the package causes and that do not concern a user's run.

Drake writes its messages (spdlog) to the Python logger ``drake``.  One of them appears
in every run on the contact plant: the plant's ground is a rigid ``HalfSpace``, and when
the diagram's context is created Drake's deformable-contact machinery says that it
cannot report contact between deformable bodies and rigid half spaces.  The contact
plant has no deformable body, so the line is only noise; :func:`filter_package_messages`
drops exactly that message (by its text) and nothing else.
"""

import logging
from contextlib import contextmanager

__all__ = ["HALF_SPACE_MESSAGE", "PackageMessageFilter", "drake_messages_filtered",
           "filter_package_messages"]

#: The start of Drake's message about rigid half spaces and deformable contact.
HALF_SPACE_MESSAGE = "Rigid (non-deformable) half spaces are not currently supported"

_DRAKE = logging.getLogger("drake")


class PackageMessageFilter(logging.Filter):
    """Drops the Drake messages that the package's own models cause (see the module)."""

    messages = (HALF_SPACE_MESSAGE,)

    def filter(self, record: logging.LogRecord) -> bool:
        text = record.getMessage()
        return not any(text.startswith(m) for m in self.messages)


def filter_package_messages() -> None:
    """Install :class:`PackageMessageFilter` on the ``drake`` logger, once per process.
    Call it where the package adds its ground half space (the message appears later,
    when a context of the diagram is created, by the package or by the user)."""
    if not any(isinstance(f, PackageMessageFilter) for f in _DRAKE.filters):
        _DRAKE.addFilter(PackageMessageFilter())


@contextmanager
def drake_messages_filtered():
    """The same filter for the duration of a ``with`` block only."""
    installed = PackageMessageFilter()
    _DRAKE.addFilter(installed)
    try:
        yield
    finally:
        _DRAKE.removeFilter(installed)
