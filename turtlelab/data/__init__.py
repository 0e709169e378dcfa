"""Where the labs' files live: one helper, so notebooks never depend on the working directory.

The files ship inside the package (``turtlelab/data/``: the worlds, recorded runs), so a
wheel or a plain ``pip install .`` has them wherever it is used from.
"""

from __future__ import annotations

from pathlib import Path

from ..errors import ConfigError

__all__ = ["data_dir", "data_path", "list_data"]

_DATA_DIR = Path(__file__).resolve().parent


def data_dir() -> Path:
    """The package's data folder (worlds, recordings)."""
    return _DATA_DIR


def data_path(*parts: str) -> Path:
    """Path of a shipped data file, e.g. ``data_path("worlds", "parking.toml")``; it must exist."""
    path = data_dir().joinpath(*parts)
    if not path.exists():
        raise ConfigError(f"no data file {'/'.join(parts)!r} under {data_dir()}")
    return path


def list_data(folder: str, pattern: str = "*") -> list[Path]:
    """Sorted shipped files under <folder> matching ``pattern``."""
    return sorted((data_dir() / folder).glob(pattern))
