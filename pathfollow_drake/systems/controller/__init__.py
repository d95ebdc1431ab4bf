"""The sliding-mode controller (paper Sec. 6, Eqs. 31-37 and 34): :class:`SlidingModeController`
and its law modes (:mod:`.system`), the law (:mod:`.law`) and its compiled kernels
(:mod:`.kernels`)."""

from .law import sliding_mode_law
from .system import (
    ContinuousLaw,
    LawMode,
    SampledIntegralLaw,
    SlidingModeController,
    ZeroOrderHoldLaw,
    law_mode,
)

__all__ = ["ContinuousLaw", "LawMode", "SampledIntegralLaw", "SlidingModeController",
           "ZeroOrderHoldLaw", "law_mode", "sliding_mode_law"]
