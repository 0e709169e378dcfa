"""Where the labs' files live: one helper, so notebooks never depend on the working directory."""

from __future__ import annotations

from pathlib import Path

from .errors import ConfigError

__all__ = ["data_dir", "data_path", "list_data"]

_DATA_DIR = Path(__file__).resolve().parent.parent / "data"


def data_dir() -> Path:
    """The project's data/ folder (worlds, recordings)."""
    if not _DATA_DIR.is_dir():
        raise ConfigError(
            f"turtlelab's data folder is missing at {_DATA_DIR}; install turtlelab from its source "
            'checkout with: pip install -e "."'
        )
    return _DATA_DIR


def data_path(*parts: str) -> Path:
    """Path of a file under data/, e.g. ``data_path("worlds", "parking.toml")``; it must exist."""
    path = data_dir().joinpath(*parts)
    if not path.exists():
        raise ConfigError(f"no data file {'/'.join(parts)!r} under {data_dir()}")
    return path


def list_data(folder: str, pattern: str = "*") -> list[Path]:
    """Sorted files under data/<folder> matching ``pattern``."""
    return sorted((data_dir() / folder).glob(pattern))
