"""mamm.Motion from arrays (the constructor the Blender add-on reads an action back with),
mamm.Motion.end_sites and mamm.ALIGN_OPTION_HELP.
    PYTHONPATH=build/ci/python /usr/bin/python3 -m pytest -q python/tests/test_motion_arrays.py
"""
import pathlib

import numpy as np
import pytest

import mamm

CLIP = pathlib.Path(__file__).resolve().parents[2] / "data" / "cmu_01_01_30fps.bvh"


@pytest.fixture(scope="module")
def clip():
    return mamm.read_bvh(str(CLIP))


def arrays(m):
    return dict(joint_names=m.joint_names, parents=m.parents, offsets=m.offsets,
                channels=m.channels, translations=m.translations, rotations=m.rotations,
                fps=m.fps, end_sites=m.end_sites)


def test_round_trip_is_exact(clip):
    # The same skeleton, frames and rate: the written BVH is byte for byte the original's.
    copy = mamm.Motion(**arrays(clip))
    assert mamm.format_bvh(copy) == mamm.format_bvh(clip)
    assert copy.end_sites == clip.end_sites
    assert sum(e is not None for e in clip.end_sites) == 7  # the file's 7 End Sites
    np.testing.assert_array_equal(copy.positions(), clip.positions())


def test_rotations_are_normalised_and_end_sites_optional(clip):
    a = arrays(clip)
    a["rotations"] = np.asarray(clip.rotations) * 3.0
    del a["end_sites"]
    m = mamm.Motion(**a)
    np.testing.assert_allclose(m.rotations, clip.rotations, atol=1e-15)
    assert m.end_sites == [None] * clip.joints
    np.testing.assert_allclose(m.positions(), clip.positions(), atol=1e-9)


@pytest.mark.parametrize("change, message", [
    (dict(parents=[-1, -1]), "describe the same 31 joints"),
    (dict(channels=[["Xposition", "Wrotation"]] + [["Zrotation"]] * 30),
     "channels[0]: unknown channel 'Wrotation'"),
    (dict(translations=np.zeros((3, 5))), "translations must be a finite (F, 3J) array"),
    (dict(rotations=np.zeros((2, 31, 4))), "rotations must be an (F, J, 4) array"),
    (dict(fps=0.0), "fps must be > 0"),
    (dict(end_sites=[None]), "end_sites needs one entry"),
])
def test_bad_arrays_name_the_field(clip, change, message):
    a = arrays(clip)
    a.update(change)
    with pytest.raises(ValueError, match=__import__("re").escape(message)):
        mamm.Motion(**a)


def test_zero_quaternion_and_bad_hierarchy_are_refused(clip):
    a = arrays(clip)
    q = np.array(clip.rotations)
    q[4, 2] = 0.0
    a["rotations"] = q
    with pytest.raises(ValueError, match=r"rotations\[4, 2\] is not a finite non-zero quaternion"):
        mamm.Motion(**a)
    a = arrays(clip)
    a["parents"] = [-1] + [5] * 30  # joint 1's parent after it
    with pytest.raises(ValueError):
        mamm.Motion(**a)


def qmul(a, b):
    """Hamilton product of (..., 4) (w, x, y, z) arrays."""
    aw, ax, ay, az = np.moveaxis(a, -1, 0)
    bw, bx, by, bz = np.moveaxis(b, -1, 0)
    return np.stack((aw * bw - ax * bx - ay * by - az * bz, aw * bx + ax * bw + ay * bz - az * by,
                     aw * by - ax * bz + ay * bw + az * bx, aw * bz + ax * by - ay * bx + az * bw),
                    axis=-1)


def test_up_axis_is_guessed(clip):
    assert clip.up_axis == "y"  # a CMU file
    # The same motion turned Z-up by T = +90 degrees about X, (x, y, z) -> (x, -z, y): offsets,
    # translations and End Sites turned, every local rotation q -> T q T^-1.
    turn = lambda v: np.stack((v[..., 0], -v[..., 2], v[..., 1]), axis=-1)  # noqa: E731
    a = arrays(clip)
    a["offsets"] = turn(np.array(clip.offsets))
    a["translations"] = turn(np.array(clip.translations).reshape(clip.frames, -1, 3)).reshape(
        clip.frames, -1)
    a["end_sites"] = [None if e is None else tuple(turn(np.array(e))) for e in clip.end_sites]
    t = np.array([np.sqrt(0.5), np.sqrt(0.5), 0.0, 0.0])
    a["rotations"] = qmul(qmul(t, np.array(clip.rotations)), t * [1, -1, -1, -1])
    turned = mamm.Motion(**a)
    np.testing.assert_allclose(turned.positions(), turn(clip.positions()), atol=1e-9)
    assert turned.up_axis == "z"


def test_option_help_covers_the_defaults():
    assert set(mamm.ALIGN_OPTION_HELP) == set(mamm.ALIGN_DEFAULTS)
    assert "default" in mamm.ALIGN_OPTION_HELP["alpha"]
