"""filterpy, checked once where it is imported.

filterpy 1.4.5 (2018) predates numpy 2: its ``filterpy.stats.multivariate_gaussian``
calls ``np.array(x, copy=False)``, which numpy 2 turns into a ValueError whenever a copy
is needed, and its ``ExtendedKalmanFilter.update`` never sets ``SI``, so ``mahalanobis``
reads a stale zero matrix. filterpy 2.0.0 fixes both; the package requires it, and this
guard says so plainly if an older one is installed next to numpy 2.
"""

from __future__ import annotations

import numpy as np

try:
    import filterpy
    from filterpy.kalman import ExtendedKalmanFilter
except ImportError as error:  # pragma: no cover - filterpy is a required dependency
    raise ImportError('turtlelab.localisation needs filterpy >= 2.0: pip install "filterpy>=2.0"') from error

__all__ = ["ExtendedKalmanFilter", "FILTERPY_VERSION", "filterpy_supports_numpy"]


def _major(version: str) -> int:
    return int(version.split(".")[0])


FILTERPY_VERSION: str = filterpy.__version__


def filterpy_supports_numpy(filterpy_version: str = FILTERPY_VERSION, numpy_version: str = np.__version__) -> bool:
    """False for the known-bad pair: filterpy < 2 with numpy >= 2."""
    return not (_major(numpy_version) >= 2 and _major(filterpy_version) < 2)


if not filterpy_supports_numpy():  # pragma: no cover - depends on the installed versions
    raise ImportError(
        f"filterpy {FILTERPY_VERSION} does not work with numpy {np.__version__} "
        '(filterpy.stats fails under numpy 2); upgrade it: pip install "filterpy>=2.0"'
    )
