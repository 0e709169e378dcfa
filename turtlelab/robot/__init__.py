"""The real TurtleBot3 backend over rosbridge (roslibpy). Not available yet.

``turtlelab.connect("ros")`` raises BackendUnavailableError until this backend lands; the
contract it must meet is ``turtlelab.contract.Robot``, checked by ``turtlelab.check_robot``.
"""

from ..errors import BackendUnavailableError

__all__ = ["connect_ros"]


def connect_ros(**options):
    raise BackendUnavailableError(
        "the 'ros' backend is not implemented yet; use the simulator: turtlelab.connect('sim')"
    )
