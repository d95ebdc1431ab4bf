"""What differs between the Drake releases the package supports (1.51 to the newest), in
one place: the rest of the package asks here instead of comparing versions.

- TAMSI, deprecated in 1.51, is gone since 1.57: the contact plant's discrete
  approximations are SAP's on every release, so no run warns of a deprecation.
- ``SimulatorConfig.publish_every_time_step`` is gone since 1.58: a scenario's
  ``simulator:`` is Drake's own ``SimulatorConfig`` and is copied whole, never field by
  field, so it has the fields of the installed release.
- Drake's CENIC integrator (``pydrake.multibody.cenic``, ``integration_scheme="cenic"``)
  exists since 1.51 (:func:`has_cenic`).
"""

from importlib.metadata import PackageNotFoundError, version

__all__ = ["DISCRETE_CONTACT_APPROXIMATIONS", "DRAKE_VERSION", "has_cenic"]


def _release() -> tuple[int, int]:
    try:
        text = version("drake")
    except PackageNotFoundError:  # a build of Drake not installed from a wheel
        import pydrake

        text = getattr(pydrake, "__version__", "0.0")
    major, minor = (int("".join(c for c in part if c.isdigit()) or 0)
                    for part in text.split(".")[:2])
    return major, minor


#: ``(major, minor)`` of the Drake that is installed.
DRAKE_VERSION = _release()

#: The contact plant's discrete contact approximations (SAP and its variants).
DISCRETE_CONTACT_APPROXIMATIONS = ("sap", "similar", "lagged")


def has_cenic() -> bool:
    """Whether this Drake has the CENIC integrator (asked when needed: importing it costs
    start-up time)."""
    try:
        import pydrake.multibody.cenic  # noqa: F401
    except ImportError:
        return False
    return True
