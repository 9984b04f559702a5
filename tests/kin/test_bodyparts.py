"""Tests of reebkin.kin.bodyparts: branch and joint names, the human-like topology."""

import pytest

from reebkin.kin.bodyparts import (BRANCHES, FIVE, LIMB_LINKS, LIMBS, PAIRS, SPINE_NAMES, SPINE_SHARES,
                              end_joint, limb_kind, rigid_groups)


def test_the_five_and_the_limbs_follow_the_branches():
    assert BRANCHES[0] == "trunk" and FIVE == BRANCHES[1:] and LIMBS == FIVE[1:]
    assert set(LIMB_LINKS) == set(LIMBS)
    assert [b for pair in PAIRS for b in pair] == list(LIMBS)
    assert all(left.startswith("left_") and right.startswith("right_") for left, right in PAIRS)


@pytest.mark.parametrize("count", sorted(SPINE_NAMES))
def test_spine_names_and_shares_match_with_the_chest_at_the_middle(count):
    names, shares = SPINE_NAMES[count], SPINE_SHARES[count]
    assert len(names) == len(shares) == count
    assert shares[names.index("chest")] == 0.5 and list(shares) == sorted(shares)


def test_end_joint_and_limb_kind():
    assert [end_joint(b) for b in FIVE] == ["head_end", "left_arm_end", "right_arm_end",
                                           "left_leg_end", "right_leg_end"]
    assert [limb_kind(b) for b in LIMBS] == ["arm", "arm", "leg", "leg"]


def test_rigid_groups_of_one_spine_joint_share_it():
    pelvis, thorax = rigid_groups(("chest",))
    assert pelvis == ("pelvis", "chest", "left_hip", "right_hip")
    assert thorax == ("chest", "neck", "left_shoulder", "right_shoulder")
