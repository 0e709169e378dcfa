"""The exceptions turtlelab raises.

Each subclasses the builtin a student would expect to catch (``ValueError`` for a bad
value, ``ImportError`` for a missing extra), so ``except ValueError`` works, while tests
and careful code can catch the precise type.
"""

from __future__ import annotations

import difflib
from collections.abc import Iterable

__all__ = [
    "TurtlelabError",
    "ConfigError",
    "WorldFileError",
    "MissingExtraError",
    "MessageError",
    "unknown_name_error",
]


class TurtlelabError(Exception):
    """Base class of every turtlelab error."""


class ConfigError(TurtlelabError, ValueError):
    """A bad argument or option: the message names it, the value and what is allowed."""


class WorldFileError(TurtlelabError, ValueError):
    """A world file that cannot be loaded: the message names the file, the key and the value."""


class MessageError(TurtlelabError, ValueError):
    """A ROS message (rosbridge JSON) that does not fit its type or the protocol; the text says which field and why."""


class MissingExtraError(TurtlelabError, ImportError):
    """An optional dependency is missing; the message gives the pip command that installs it."""

    def __init__(self, module: str, extra: str, purpose: str):
        super().__init__(
            f"{purpose} needs the '{module}' package, which is not installed. "
            f'Install it with: pip install "turtlelab[{extra}]"'
        )


def unknown_name_error(kind: str, name: object, allowed: Iterable[str]) -> ConfigError:
    """A ConfigError for an unknown name, listing the allowed ones and a close match if any."""
    allowed = sorted(allowed)
    message = f"unknown {kind} {name!r}; allowed: {', '.join(map(repr, allowed))}"
    if isinstance(name, str):
        close = difflib.get_close_matches(name, allowed, n=1)
        if close:
            message += f". Did you mean {close[0]!r}?"
    return ConfigError(message)
