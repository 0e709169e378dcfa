"""Maps on disk in the ROS map_server format: a PGM image plus a YAML file.

The YAML (ROS 1 map_server, ROS 2 nav2_map_server, and most map viewers read it)::

    image: parking.pgm           # relative to the YAML file
    mode: trinary
    resolution: 0.025            # [m / pixel]
    origin: [-0.2, -0.2, 0.0]    # world pose (x, y, yaw) of the lower-left pixel
    negate: 0
    occupied_thresh: 0.65
    free_thresh: 0.196

A pixel's shade s = value / 255 gives the occupancy  occ = 1 - s  (``occ = s`` with
negate: 1); occ > occupied_thresh is occupied, occ < free_thresh free, anything else
unknown. Saving writes what map_saver writes: 0 (black) occupied, 254 free, 205 unknown.
Row 0 of the image is the top of the map (largest y), so rows are flipped on the way.

free_thresh is 0.196, ROS 1's map_saver default, not nav2's 0.25: the unknown shade 205
means occ = 50/255 = 0.1961, which is unknown only below a threshold under 0.1961. With
0.25, a loader would read every unknown pixel as free.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from .._validate import probability_float
from ..errors import ConfigError
from .grid import OccupancyGrid, SensorModel, logit

__all__ = ["save_map", "load_map", "read_pgm", "write_pgm"]

OCCUPIED_SHADE, FREE_SHADE, UNKNOWN_SHADE = 0, 254, 205
_MODES = ("trinary", "scale")


def write_pgm(path: str | Path, image: np.ndarray) -> None:
    """Write an (h, w) uint8 image as a binary PGM (P5), row 0 at the top."""
    image = np.asarray(image)
    if image.ndim != 2 or image.dtype != np.uint8:
        raise ConfigError(f"image must be a 2-D uint8 array, got {image.dtype} of shape {image.shape}")
    h, w = image.shape
    with open(path, "wb") as f:
        f.write(f"P5\n# turtlelab occupancy map\n{w} {h}\n255\n".encode("ascii"))
        f.write(np.ascontiguousarray(image).tobytes())


def read_pgm(path: str | Path) -> np.ndarray:
    """Read a PGM image (binary P5 or ASCII P2, max value up to 65535) as an (h, w) float array in [0, 1]."""
    data = Path(path).read_bytes()
    tokens: list[bytes] = []
    i = 0
    while len(tokens) < 4:  # magic, width, height, maxval; '#' starts a comment
        while i < len(data) and data[i : i + 1].isspace():
            i += 1
        if i >= len(data):
            raise ConfigError(f"{path}: not a PGM image (its header ends early)")
        if data[i : i + 1] == b"#":
            i = data.index(b"\n", i) + 1 if b"\n" in data[i:] else len(data)
            continue
        j = i
        while j < len(data) and not data[j : j + 1].isspace():
            j += 1
        tokens.append(data[i:j])
        i = j
    magic = tokens[0]
    if magic not in (b"P5", b"P2"):
        raise ConfigError(f"{path}: not a PGM image (magic {magic!r}; allowed: b'P5', b'P2')")
    try:
        w, h, maxval = (int(t) for t in tokens[1:])
    except ValueError:
        raise ConfigError(f"{path}: bad PGM header {tokens!r}") from None
    if not (w > 0 and h > 0 and 0 < maxval < 65536):
        raise ConfigError(f"{path}: bad PGM size or max value: {w} x {h}, max {maxval}")
    if magic == b"P5":
        dtype = np.dtype(np.uint8) if maxval < 256 else np.dtype(">u2")
        body = data[i + 1 : i + 1 + w * h * dtype.itemsize]  # one whitespace byte after maxval
        if len(body) != w * h * dtype.itemsize:
            raise ConfigError(f"{path}: PGM pixel data too short for {w} x {h}")
        pixels = np.frombuffer(body, dtype=dtype)
    else:
        pixels = np.array(data[i:].split()[: w * h], dtype=np.int64)
        if pixels.size != w * h:
            raise ConfigError(f"{path}: PGM pixel data too short for {w} x {h}")
    return pixels.reshape(h, w).astype(float) / maxval


def save_map(grid: OccupancyGrid, yaml_path: str | Path, *, occupied_thresh: float = 0.65, free_thresh: float = 0.196) -> Path:
    """Save ``grid`` as ``<name>.yaml`` + ``<name>.pgm`` (trinary, as map_saver does); returns the YAML path."""
    if not isinstance(grid, OccupancyGrid):
        raise ConfigError(f"grid must be a turtlelab.mapping.OccupancyGrid, got {type(grid).__name__}")
    occupied_thresh = probability_float("occupied_thresh", occupied_thresh)
    free_thresh = probability_float("free_thresh", free_thresh)
    if not free_thresh < occupied_thresh:
        raise ConfigError(f"free_thresh must be below occupied_thresh, got free_thresh={free_thresh}, occupied_thresh={occupied_thresh}")
    yaml_path = Path(yaml_path)
    if yaml_path.suffix != ".yaml":
        raise ConfigError(f"yaml_path must end in .yaml, got {str(yaml_path)!r}")
    image_path = yaml_path.with_suffix(".pgm")
    image = np.full(grid.shape, UNKNOWN_SHADE, dtype=np.uint8)
    image[grid.free(free_thresh)] = FREE_SHADE
    image[grid.occupied(occupied_thresh)] = OCCUPIED_SHADE
    write_pgm(image_path, image[::-1])  # row 0 of the image is the top of the map
    x0, y0 = grid.origin_m
    yaml_path.write_text(
        f"image: {image_path.name}\n"
        "mode: trinary\n"
        f"resolution: {grid.resolution_m!r}\n"
        f"origin: [{float(x0)!r}, {float(y0)!r}, 0.0]\n"
        "negate: 0\n"
        f"occupied_thresh: {occupied_thresh!r}\n"
        f"free_thresh: {free_thresh!r}\n",
        encoding="utf-8",
    )
    return yaml_path


def load_map(yaml_path: str | Path, sensor: SensorModel = SensorModel()) -> OccupancyGrid:
    """Load a map_server map (YAML + PGM) as an OccupancyGrid.

    Occupied cells get the log-odds bound l_max, free ones l_min, unknown 0. In ``scale``
    mode each pixel keeps its own occupancy, clipped to the bounds.
    """
    import yaml  # PyYAML, a core dependency; imported here so `import turtlelab` stays light

    yaml_path = Path(yaml_path)
    try:
        meta = yaml.safe_load(yaml_path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise ConfigError(f"no map file {str(yaml_path)!r}") from None
    if not isinstance(meta, dict):
        raise ConfigError(f"{yaml_path}: a map YAML must be a mapping of keys, got {meta!r}")
    for key in ("image", "resolution", "origin"):
        if key not in meta:
            raise ConfigError(f"{yaml_path}: missing required key {key!r}")
    mode = meta.get("mode", "trinary")
    if mode not in _MODES:
        raise ConfigError(f"{yaml_path}: mode: unsupported {mode!r}; allowed: {', '.join(map(repr, _MODES))}")
    origin = meta["origin"]
    if not (isinstance(origin, list) and len(origin) == 3 and all(isinstance(v, (int, float)) and math.isfinite(v) for v in origin)):
        raise ConfigError(f"{yaml_path}: origin must be [x, y, yaw] of 3 finite numbers, got {origin!r}")
    if abs(origin[2]) > 1e-12:
        raise ConfigError(f"{yaml_path}: origin yaw must be 0 (rotated maps are not supported), got {origin[2]!r}")
    negate = meta.get("negate", 0)
    if negate not in (0, 1, True, False):
        raise ConfigError(f"{yaml_path}: negate must be 0 or 1, got {negate!r}")
    occupied_thresh = probability_float(f"{yaml_path}: occupied_thresh", meta.get("occupied_thresh", 0.65))
    free_thresh = probability_float(f"{yaml_path}: free_thresh", meta.get("free_thresh", 0.196))
    image_path = Path(meta["image"])
    if not image_path.is_absolute():
        image_path = yaml_path.parent / image_path
    if not image_path.is_file():
        raise ConfigError(f"{yaml_path}: image {str(meta['image'])!r} not found at {image_path}")

    shade = read_pgm(image_path)[::-1]  # bottom row first, as the grid is indexed
    occ = shade if negate else 1.0 - shade
    grid = OccupancyGrid(occ.shape, meta["resolution"], origin[:2], sensor)
    if mode == "trinary":
        grid.log_odds[occ > occupied_thresh] = sensor.l_max
        grid.log_odds[occ < free_thresh] = sensor.l_min
    else:
        inside = np.clip(occ, 1e-6, 1 - 1e-6)
        grid.log_odds[:] = np.clip(logit(inside), sensor.l_min, sensor.l_max)
        grid.log_odds[occ > occupied_thresh] = sensor.l_max
        grid.log_odds[occ < free_thresh] = sensor.l_min
    return grid
