"""Step (1) of the paper: silhouettes by background subtraction and the visual hull.

Only numpy, OpenCV and reebkin itself are imported here, so the cheap
silhouette and hull stages stay cheap.
"""

import lazy_loader

# Submodules load on first use: a stage pays only for the libraries its own modules need.
__getattr__, __dir__, __all__ = lazy_loader.attach(__name__, submod_attrs={
    "carve": ["HullCarver", "HullParams", "VisualHull", "carve", "common_view_bounds",
              "load_dropped", "load_hull", "save_hull"],
    "consistency": ["INCONSISTENT_SHARE", "most_inconsistent", "removed_shares"],
    "silhouette": ["SilhouetteExtractor", "distance_to_silhouette", "SilhouetteParams",
                   "extract_silhouette", "read_camera_frames", "read_image"],
})
