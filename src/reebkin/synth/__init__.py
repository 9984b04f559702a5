"""The synthetic CG experiment (Sec 3.2): a CG body driven by motion capture, filmed by virtual cameras.

Importing this package is cheap (numpy and scipy); open3d, OpenCV and
scikit-image are imported by the functions that use them.
"""

from .body import BODY_PARTS, BODY_ROLES, BodyModel, BodySurface, body_surface, mesh_edges_closed, stick_figure
from .builds import BODIES, body_motion, reproportion_motion
from .dataset import VIDEO_EXTENSIONS, SynthParams, load_source_motion, place_motion, synthesise_dataset
from .render import PART_COLOURS, RenderedFrame, Renderer, camera_rays, render_frame
from .studio import fit_focal, look_at, make_studio, ring_positions

__all__ = [
    "BodyModel", "BodySurface", "body_surface", "mesh_edges_closed", "stick_figure", "BODY_PARTS", "BODY_ROLES",
    "BODIES", "body_motion", "reproportion_motion",
    "look_at", "ring_positions", "fit_focal", "make_studio",
    "Renderer", "RenderedFrame", "render_frame", "camera_rays", "PART_COLOURS",
    "SynthParams", "synthesise_dataset", "load_source_motion", "place_motion", "VIDEO_EXTENSIONS",
]
