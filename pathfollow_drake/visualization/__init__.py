"""Meshcat: the robot, the path and the end-effector's trace, live and recorded
(:mod:`.meshcat`), and sliders that tune the gains while a run goes on (:mod:`.tuning`)."""

from .meshcat import (
    DesiredFrameTriad,
    PathMarkers,
    add_visualization,
    draw_path,
    frame_camera,
    start_recording,
    stop_recording,
)
from .tuning import DEFAULT_PUSH, TUNABLES, MeshcatTuning, Tunable, add_tuning

__all__ = ["DEFAULT_PUSH", "DesiredFrameTriad", "MeshcatTuning", "PathMarkers", "TUNABLES",
           "Tunable", "add_tuning", "add_visualization", "draw_path", "frame_camera",
           "start_recording", "stop_recording"]
