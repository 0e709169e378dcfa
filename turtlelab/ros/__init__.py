"""The ROS wire format, shared by the client (:mod:`turtlelab.robot`) and the virtual robot (:mod:`turtlelab.sim`).

* :mod:`.profiles` - per distribution: type names, stamp fields, rates, firmware quirks;
* :mod:`.definitions` - the message types as field lists, rosbridge's rules for incoming
  messages, NaN as null;
* :mod:`.messages` - turtlelab's readings (Odometry, Imu, Scan) and commands to JSON and back.

A message that does not fit raises :class:`turtlelab.errors.MessageError`.

Pure data and functions: nothing here opens a socket or imports roslibpy or websockets,
and nothing imports :mod:`turtlelab.robot` or :mod:`turtlelab.sim`.
"""

from .profiles import PROFILES, Profile, profile_from_types, profile_named

__all__ = ["Profile", "PROFILES", "profile_named", "profile_from_types"]
