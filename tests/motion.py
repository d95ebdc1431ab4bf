"""The closed loop's motion as a reference: central differences of a port along it."""

import numpy as np


def rate_along_motion(built, context, port_name: str, h: float = 1e-6) -> np.ndarray:
    """The central difference of the controller's output ``port_name`` along the motion
    of the whole diagram at ``context``: continuous state ``x +- h x'`` at ``t +- h``
    (probe contexts of their own; ``context`` is left as it is)."""
    x = context.get_continuous_state_vector().CopyToVector()
    t = context.get_time()
    xdot = built.diagram.EvalTimeDerivatives(context).CopyToVector()
    port = built.controller.GetOutputPort(port_name)
    values = []
    for sign in (1.0, -1.0):
        probe = built.diagram.CreateDefaultContext()
        probe.SetTime(t + sign * h)
        probe.SetContinuousState(x + sign * h * xdot)
        values.append(port.Eval(built.controller.GetMyContextFromRoot(probe)).copy())
    return (values[0] - values[1]) / (2 * h)
