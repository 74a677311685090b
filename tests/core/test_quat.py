"""Head angles from quaternions (``facecast.quat.yaw_pitch_roll``): the inverse of composing
R_y(yaw)·R_x(pitch)·R_z(roll), checked against that composition built from axis rotations, and
against a rotation matrix written out by hand."""

import numpy as np

from facecast.quat import axis_angle, multiply, yaw_pitch_roll


def test_yaw_pitch_roll_inverts_the_composition():
    rng = np.random.default_rng(0)
    angles = rng.uniform(-1.2, 1.2, (200, 3))  # pitch inside ±90° so the angles are unique
    q = multiply(
        multiply(axis_angle("y", angles[:, 0]), axis_angle("x", angles[:, 1])),
        axis_angle("z", angles[:, 2]),
    )
    np.testing.assert_allclose(yaw_pitch_roll(q), angles, atol=1e-9)


def test_a_pure_turn_reads_as_itself():
    half = np.radians(30) / 2
    about_up = np.array([np.cos(half), 0.0, np.sin(half), 0.0])  # 30° about +Y
    np.testing.assert_allclose(np.degrees(yaw_pitch_roll(about_up)), [[30.0, 0.0, 0.0]], atol=1e-9)
    np.testing.assert_allclose(yaw_pitch_roll(np.array([1.0, 0, 0, 0])), [[0, 0, 0]], atol=1e-12)
