"""Tests of reebkin.kin.shapeweights: the volume fit's term weights."""

import dataclasses
import subprocess
import sys

import pytest

from reebkin.kin.integrate_params import IntegrateParams
from reebkin.kin.shapefit import ShapeFitWeights as FromFit
from reebkin.kin.shapeweights import ShapeFitWeights


def test_one_class_and_one_default_for_the_fit_and_the_config():
    assert FromFit is ShapeFitWeights
    assert IntegrateParams().chain_pose_coverage == ShapeFitWeights().coverage


def test_weights_are_frozen():
    with pytest.raises(dataclasses.FrozenInstanceError):
        ShapeFitWeights().coverage = 0.0


def test_reading_the_integrate_options_does_not_import_the_fit():
    # Every configuration check reads the options: the fit and its scipy modules stay unloaded.
    code = ("import sys, reebkin.kin.integrate_params; "
            "print(sorted(m for m in ('reebkin.kin.shapefit', 'scipy.ndimage', 'scipy.optimize') "
            "if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]"
