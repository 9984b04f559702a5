"""The weights of the per-frame volume fit's terms (:func:`reebkin.kin.shapefit.fit_frame`).

Kept apart from the fit so that the integrate stage's options
(:mod:`reebkin.kin.integrate_params`), which every configuration check reads,
take the coverage weight's default and the fit's starts from here without
importing the fit and its scipy modules.
"""

import dataclasses

__all__ = ["ShapeFitWeights", "FIT_STARTS"]

#: Where each frame's volume fit starts (:func:`reebkin.kin.shapefit.fit_volumes`): 'track'
#: also from the previous frame's fit, 'prior' from the frame's own chains joints only. The
#: first is the default: mean Edist of the development datasets 1.576 % of height against
#: 1.626 (README, "Generalisation ... (session 14)").
FIT_STARTS = ("track", "prior")


@dataclasses.dataclass(frozen=True)
class ShapeFitWeights:
    """Square roots of the weights of the volume fit's terms (per metre).

    The data terms (inside, silhouettes, coverage) are zero where the bones
    already agree with the frame's data; the anchor term (prior) holds the
    joints where they are. So a joint is moved only as far as the data
    demand ("do no harm"): a joint of a bone outside the body by ``d`` moves
    about ``d`` times ``inside**2 / (inside**2 + prior**2)``.

    The inside and silhouette terms say where a bone may not be; only the
    coverage term says where a limb is when the frame's Reeb graph lost it
    (a forearm against the torso lies inside the hull and every silhouette
    wherever it is folded, but leaves its own voxels unexplained).

    Attributes
    ----------
    inside : float
        Per bone (its samples' mean): bone samples less than their share of
        the link's thickness inside the hull.
    silhouette : float
        Per bone and camera: bone samples outside the camera's silhouette.
    coverage : float
        Hull voxels farther from every bone than its thickness (per term mean).
        3 was chosen on the development datasets (README, "Generalisation ...
        (session 12)": 1, 3 and 10 against off; 10 does as well held out but
        costs the silhouettes and child_rope's left/right labels).
    prior : float
        Per joint: against the chains solution of the frame.
    """

    inside: float = 1.0
    silhouette: float = 1.0
    coverage: float = 3.0
    prior: float = 0.1
