"""The synthetic CG experiment (Sec 3.2): a CG body driven by motion capture, filmed by virtual cameras.

Importing this package is cheap (numpy and scipy); open3d, OpenCV and
scikit-image are imported by the functions that use them.
"""

import importlib

# Names are imported on first use: reebkin.config reads synth.builds.BODIES for its schema, and
# every stage and the Snakefile import reebkin.config, so the body and the renderer must not load
# with it.
_LAZY = {
    **dict.fromkeys(("BODY_PARTS", "BODY_ROLES", "BodyModel", "BodySurface", "body_surface",
                     "mesh_edges_closed", "stick_figure"), "body"),
    **dict.fromkeys(("BODIES", "body_motion", "reproportion_motion"), "builds"),
    **dict.fromkeys(("VIDEO_EXTENSIONS", "SynthParams", "load_source_motion", "place_motion",
                     "synthesise_dataset"), "dataset"),
    **dict.fromkeys(("PART_COLOURS", "RenderedFrame", "Renderer", "camera_rays", "render_frame"), "render"),
    **dict.fromkeys(("fit_focal", "look_at", "make_studio", "ring_positions"), "studio"),
}

__all__ = [
    "BodyModel", "BodySurface", "body_surface", "mesh_edges_closed", "stick_figure", "BODY_PARTS", "BODY_ROLES",
    "BODIES", "body_motion", "reproportion_motion",
    "look_at", "ring_positions", "fit_focal", "make_studio",
    "Renderer", "RenderedFrame", "render_frame", "camera_rays", "PART_COLOURS",
    "SynthParams", "synthesise_dataset", "load_source_motion", "place_motion", "VIDEO_EXTENSIONS",
]


def __getattr__(name):
    if name in _LAZY:
        return getattr(importlib.import_module(f".{_LAZY[name]}", __name__), name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__():
    return sorted(__all__)
