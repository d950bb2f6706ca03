"""Type stubs of the private Rust extension ``mrlsp_env._core`` (see ``mrlsp_env.grid``)."""

import numpy as np
import numpy.typing as npt

__version__: str
__build__: str  # "release" or "debug"

def distance_field(
    traversable: npt.NDArray[np.uint8], sources: npt.NDArray[np.int64]
) -> npt.NDArray[np.float64]:
    """Exact 8-connected distances [cells] from the nearest source; inf where unreachable."""

def shortest_path(distances: npt.NDArray[np.float64], row: int, col: int) -> npt.NDArray[np.int64]:
    """Cells ``int64[k, 2]`` of a shortest path from a source to ``(row, col)``."""

def inflate(occupied: npt.NDArray[np.uint8], radius_cells: float) -> npt.NDArray[np.uint8]:
    """Occupied cells grown by a Euclidean disc of ``radius_cells``."""

def connected_components(
    mask: npt.NDArray[np.uint8], connectivity: int
) -> tuple[npt.NDArray[np.int32], int]:
    """Labels ``int32[rows, cols]`` (0 background, 1..count in raster order) and count."""
