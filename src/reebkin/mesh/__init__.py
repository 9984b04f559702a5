"""Surface meshes of visual hulls (paper Sec 2.1 step 2) and their PLY files.

Importing this package is cheap: scikit-image loads lazily and Open3D only
when a mesh is decimated, so the Reeb stage can read PLY files quickly.
"""

from .plyio import read_ply, write_ply
from .surface import MeshParams, SurfaceCheck, check_surface, extract_surface, prepare_surface, taubin_smooth

__all__ = ["MeshParams", "SurfaceCheck", "check_surface", "extract_surface", "prepare_surface", "taubin_smooth",
           "read_ply", "write_ply"]
