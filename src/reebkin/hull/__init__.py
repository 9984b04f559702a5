"""Step (1) of the paper: silhouettes by background subtraction and the visual hull.

Only numpy, OpenCV and reebkin itself are imported here, so the cheap
silhouette and hull stages stay cheap.
"""

from .carve import (HullCarver, HullParams, VisualHull, carve, common_view_bounds, load_dropped, load_hull,
                    save_hull)
from .consistency import INCONSISTENT_SHARE, most_inconsistent, removed_shares
from .silhouette import (SilhouetteExtractor, distance_to_silhouette, SilhouetteParams, extract_silhouette, read_camera_frames,
                         read_image)

__all__ = ["HullCarver", "HullParams", "VisualHull", "carve", "common_view_bounds", "load_dropped",
           "load_hull", "save_hull", "INCONSISTENT_SHARE", "most_inconsistent", "removed_shares",
           "SilhouetteExtractor", "SilhouetteParams", "distance_to_silhouette", "extract_silhouette", "read_camera_frames", "read_image"]
