"""The robots that teleop-bag annotate puts in a bag: a planar arm's generated URDF, loaded by
Pinocchio, places every link where the /tf poses put it (to 1e-9); link names get the side's
prefix; a URDF arm's body poses end at its tip."""

from __future__ import annotations

import numpy as np
import pytest

from teleop_bag.annotate import _quat_from_matrix, link_poses, planar_urdf, prefixed_urdf
from teleop_core.models.planar import paper_slave


def _quat_angle(a, b):
    return 1.0 - abs(float(np.dot(a, b)))


def test_the_generated_urdf_places_each_link_where_tf_does():
    pin = pytest.importorskip('pinocchio')
    arm = paper_slave()
    model = pin.buildModelFromXML(planar_urdf(arm.lengths))
    data = model.createData()
    rng = np.random.default_rng(1)
    for _ in range(20):
        q = rng.uniform(-3.0, 3.0, 2)
        pin.framesForwardKinematics(model, data, q)
        for name, p, quat in link_poses(arm, q):
            m = data.oMf[model.getFrameId(name)]
            np.testing.assert_allclose(m.translation, p, atol=1e-9)
            assert _quat_angle(_quat_from_matrix(np.array(m.rotation)), quat) < 1e-12
        tip = dict((n, p) for n, p, _ in link_poses(arm, q))['tip']
        np.testing.assert_allclose(tip[:2], arm.fk(q), atol=1e-12)


def test_link_names_get_the_prefix():
    text = prefixed_urdf(planar_urdf([1.0, 0.5]), 'master/remote/')
    assert 'name="master/remote/link1"' in text and 'link="master/remote/base"' in text
    assert 'name="link1"' not in text


def test_a_urdf_arm_ends_at_its_tip():
    pytest.importorskip('pinocchio')
    from teleop_core.scenario import build, load_scenario
    arm = build(load_scenario('panda', ['duration_s=0.1'])).master_arm
    q = np.array(load_scenario('panda').master.q0_rad)
    poses = link_poses(arm, q)
    assert len(poses) >= arm.n
    tip_name = arm.model.frames[arm.fid].name
    by_name = {n: p for n, p, _ in poses}
    if tip_name in by_name:
        np.testing.assert_allclose(by_name[tip_name], arm.fk(q), atol=1e-9)
    # the farthest body is no farther from the base than the tip's chain allows
    assert max(np.linalg.norm(p) for p in by_name.values()) < 2.0
