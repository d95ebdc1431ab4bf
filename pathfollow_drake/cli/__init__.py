"""The command line, ``pathfollow-drake`` (:func:`main`): ``run``, ``study`` and
``scenarios`` (:mod:`.main`), and the one line about each named scenario and study that
``scenarios`` prints (:mod:`.catalog`)."""

from .main import main

__all__ = ["main"]
