"""Surface meshes of visual hulls (paper Sec 2.1 step 2) and their PLY files.

Importing this package is cheap: scikit-image loads lazily and Open3D only
when a mesh is decimated, so the Reeb stage can read PLY files quickly.
"""

import lazy_loader

# Submodules load on first use: a stage pays only for the libraries its own modules need.
__getattr__, __dir__, __all__ = lazy_loader.attach(__name__, submod_attrs={
    "plyio": ["read_ply", "write_ply"],
    "surface": ["MeshParams", "SurfaceCheck", "check_surface", "extract_surface",
                "prepare_surface", "taubin_smooth"],
})
