"""Live in the notebook: watch the robot while it drives, and drive it by hand.

    from turtlelab import live

    live.view(robot)      # the scan, the path, the command and the events, updating while a loop runs
    live.teleop(robot)    # arrow keys, buttons and speed sliders, with the live view beside them

Both work on either backend and with ``run`` or a hand-written loop; see
:mod:`turtlelab.live.view` and :mod:`turtlelab.live.teleop`. The page draws the frames and
reads the keys itself (anywidget), so a 10 Hz loop on a real robot keeps its timing.
"""

from .frame import Frame, read_frame
from .teleop import TeleopPanel, teleop
from .view import LiveView, view

__all__ = ["view", "teleop", "LiveView", "TeleopPanel", "Frame", "read_frame"]
