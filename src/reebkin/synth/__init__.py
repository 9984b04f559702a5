"""The synthetic CG experiment (Sec 3.2): a CG body driven by motion capture, filmed by virtual cameras.

Importing this package is cheap (numpy and scipy); open3d, OpenCV and
scikit-image are imported by the functions that use them.
"""

import lazy_loader

# Submodules load on first use: a stage pays only for the libraries its own modules need.
__getattr__, __dir__, __all__ = lazy_loader.attach(__name__, submod_attrs={
    "body": ["BODY_PARTS", "BODY_ROLES", "BodyModel", "BodySurface", "body_surface",
             "mesh_edges_closed", "stick_figure"],
    "builds": ["BODIES", "body_motion", "reproportion_motion"],
    "dataset": ["VIDEO_EXTENSIONS", "SynthParams", "load_source_motion", "place_motion",
                "synthesise_dataset"],
    "render": ["PART_COLOURS", "RenderedFrame", "Renderer", "camera_rays", "render_frame"],
    "studio": ["fit_focal", "look_at", "make_studio", "ring_positions"],
})
