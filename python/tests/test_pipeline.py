"""The pipeline in Python: mamm.Motion, BVH I/O, controls, mamm.align and the quality figures.

On the bundled CMU take 01_01 (data/cmu_01_01_30fps.bvh: 688 frames at 30 fps, 31 joints).
Alignments use short controls and stages=2, rounds=4 so the file runs in a few seconds.
    PYTHONPATH=build/ci/python /usr/bin/python3 -m pytest -q python/tests/test_pipeline.py
"""
import math
import pathlib
import os
import re

import numpy as np
import pytest

import mamm

DATA = pathlib.Path(__file__).resolve().parents[2] / "data"
CLIP = DATA / "cmu_01_01_30fps.bvh"
FAST = dict(stages=2, rounds=4)


def sine(frames, period):
    return np.sin(2 * np.pi * np.arange(frames) / period)


def same_rotation(q1, q2):
    """Largest component difference of two (..., 4) quaternion arrays, up to the sign of each."""
    return np.minimum(np.abs(q1 - q2).max(-1), np.abs(q1 + q2).max(-1)).max()


@pytest.fixture(scope="module")
def clip():
    return mamm.read_bvh(str(CLIP))


@pytest.fixture(scope="module")
def aligned(clip):
    """One plain alignment shared by the shape and report tests: 60 frames of a 20-frame sine."""
    return mamm.align(clip, sine(60, 20), **FAST)


# --- Motion and BVH I/O ----------------------------------------------------------------------


def test_read_bundled_clip(clip):
    assert (clip.frames, clip.joints, clip.fps, len(clip)) == (688, 31, 30.0, 688)
    assert clip.joint_names[0] == "Hips" and clip.parents[0] == -1
    assert all(p < j for j, p in enumerate(clip.parents))
    assert clip.channels[0] == ["Xposition", "Yposition", "Zposition", "Zrotation", "Yrotation", "Xrotation"]
    assert clip.offsets.shape == (31, 3)
    assert clip.translations.shape == (688, 93)
    assert clip.rotations.shape == (688, 31, 4)
    np.testing.assert_allclose(np.linalg.norm(clip.rotations, axis=-1), 1.0, atol=1e-12)
    assert clip.positions().shape == (688, 31, 3)
    assert clip.duration == pytest.approx(687 / 30)
    assert "688 frames at 30 fps" in repr(clip) and "31 joints" in repr(clip)
    with pytest.raises(ValueError):
        clip.translations[0, 0] = 1.0  # read-only copies, not views


def test_positions_match_translations_and_offsets(clip):
    # The root's translation is its world position; a child sits at its parent plus its OFFSET
    # rotated by the parent's global rotation, so the bone lengths are the OFFSET lengths.
    pos = clip.positions()
    np.testing.assert_allclose(pos[:, 0, :], clip.translations[:, 0:3])
    for j, p in enumerate(clip.parents):
        if p >= 0:
            bone = np.linalg.norm(pos[:, j] - pos[:, p], axis=-1)
            np.testing.assert_allclose(bone, np.linalg.norm(clip.offsets[j]), atol=1e-9)


def test_write_read_round_trip(clip, tmp_path):
    path = tmp_path / "round.bvh"
    mamm.write_bvh(path, clip)  # os.PathLike accepted
    back = mamm.read_bvh(path)
    assert (back.frames, back.joint_names, back.fps) == (clip.frames, clip.joint_names, clip.fps)
    assert np.abs(back.positions() - clip.positions()).max() <= 1e-4 * clip.rest_extent
    assert path.read_text() == mamm.format_bvh(clip)
    again = mamm.parse_bvh(mamm.format_bvh(back))
    assert np.abs(again.positions() - clip.positions()).max() <= 1e-4 * clip.rest_extent


MALFORMED = "HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0\n}\nMOTION\n"


def test_parse_error_names_file_and_line():
    with pytest.raises(mamm.IoError) as e:
        mamm.parse_bvh(MALFORMED, "bad.bvh")
    assert str(e.value) == "bad.bvh:4: OFFSET needs 3 numbers, found 2"
    assert (e.value.file, e.value.line) == ("bad.bvh", 4)
    assert isinstance(e.value, ValueError)
    with pytest.raises(mamm.IoError, match=r"^<string>:4: "):
        mamm.parse_bvh(MALFORMED)


def test_read_error_names_the_path(tmp_path):
    bad = tmp_path / "bad.bvh"
    bad.write_text(MALFORMED)
    with pytest.raises(mamm.IoError, match="^" + str(bad) + ":4: OFFSET needs 3 numbers"):
        mamm.read_bvh(bad)
    with pytest.raises(mamm.IoError, match=str(tmp_path / "missing.bvh")):
        mamm.read_bvh(tmp_path / "missing.bvh")


ONE_JOINT = "HIERARCHY\nROOT r\n{\n OFFSET 0 0 0\n CHANNELS 1 Zrotation\n}\nMOTION\nFrames: 1\nFrame Time: 0.1\n"


def test_extra_frame_lines_warn_with_the_line(tmp_path):
    with pytest.warns(UserWarning, match=r"^x.bvh:11: 2 more frame lines than 'Frames: 1' declares"):
        m = mamm.parse_bvh(ONE_JOINT + "45\n46\n47\n", "x.bvh")
    assert m.frames == 1
    path = tmp_path / "x.bvh"
    path.write_text(ONE_JOINT + "45\n46\n")
    with pytest.warns(UserWarning, match="^" + str(path) + r":11: 1 more frame line .*first 1 frame, as three.js"):
        assert mamm.read_bvh(path).frames == 1
    with pytest.warns(UserWarning, match="^" + str(path) + r":11: 1 more frame line"):
        with pytest.raises(mamm.IoError, match="too short"):  # mamm.align(path) warns too
            mamm.align(str(path), np.zeros(60))


def test_a_bvh_controls_extra_frame_lines_warn_too(tmp_path):
    # Motion to motion: the control's reader warnings reach Python as the original's do.
    control = tmp_path / "control.bvh"
    control.write_text(ONE_JOINT.replace("Frames: 1", "Frames: 20") + "".join(f"{i}\n" for i in range(21)))
    with pytest.warns(UserWarning, match="^" + str(control) + r":30: 1 more frame line than 'Frames: 20'"):
        out, _, _ = mamm.align(CLIP, control, stages=2, rounds=2)
    assert out.frames == 58  # its 20 frames at 10 fps (1.9 s) at the working 30 fps


def test_features_decode_resample_slice(clip):
    x = clip.features()
    assert x.shape == (688, 4 + 9 * 31)
    # decode(features()) rebuilds the clip: same rotations, root integrated from its steps and turns.
    back = clip.decode(x)
    assert same_rotation(back.rotations, clip.rotations) < 1e-9
    assert np.abs(back.positions() - clip.positions()).max() < 1e-6 * clip.rest_extent
    with pytest.raises(ValueError, match="features must have 283 columns"):
        clip.decode(x[:, :10])
    fast = clip.resample(60)
    assert fast.fps == 60 and fast.frames == math.floor(clip.duration * 60) + 1
    assert same_rotation(fast.rotations[::2], clip.rotations) < 1e-9
    part = clip[100:220]
    assert part.frames == 120
    np.testing.assert_array_equal(part.rotations, clip.rotations[100:220])
    np.testing.assert_array_equal(part.translations, clip.translations[100:220])
    with pytest.raises(ValueError):
        clip[::2]


# --- Controls and metrics --------------------------------------------------------------------


def test_load_control_kinds(tmp_path):
    values, fps, kind, labels = mamm.load_control(DATA / "wave_chirp.json")
    assert (values.shape, fps, kind, labels) == ((300, 1), 30.0, "wave", [])
    values, fps, kind, labels = mamm.load_control(DATA / "wave_chirp.json", fps=15)
    assert values.shape == (150, 1) and fps == 15.0
    text = tmp_path / "seq.txt"
    text.write_text("walk:10 jump:1s walk:5\n")
    values, fps, kind, labels = mamm.load_control(text)
    assert (values.shape, kind, labels) == ((45, 2), "labels", ["walk", "jump"])
    np.testing.assert_array_equal(values.sum(1), 1.0)
    csv = tmp_path / "wave.csv"
    csv.write_text("1\n2\n3\n4\n5\n")
    values, *_ = mamm.load_control(csv, control_fps=10, fps=20)  # a 0.4 s CSV at 10 fps
    assert values.shape == (9, 1)
    np.testing.assert_allclose(values[:, 0], np.linspace(1, 5, 9))
    csv.write_text("1\n2\nthree\n")
    with pytest.raises(mamm.IoError, match="^" + str(csv) + ":3: "):
        mamm.load_control(csv)
    with pytest.raises(ValueError, match="^control_type: expected wave, labels, matrix, motion, sketch or audio, got 'sound'$"):
        mamm.load_control(csv, type="sound")


def test_dominant_period_quality_and_patch_distances():
    assert mamm.dominant_period(sine(300, 25)) == pytest.approx(25, abs=1)
    assert mamm.dominant_period(np.stack([sine(300, 40), sine(300, 40)], 1)) == pytest.approx(40, abs=1)
    x = np.stack([sine(200, 25), np.cos(2 * np.pi * np.arange(200) / 25)], 1)
    q = mamm.quality(x, x[:100], x[:100, :1])
    assert set(q) == {"structure", "spread", "fidelity", "static", "jitter"}
    assert q["fidelity"] == pytest.approx(0, abs=1e-6)  # every output patch is an original patch
    assert q["jitter"] == pytest.approx(1, rel=0.1)
    with pytest.raises(ValueError, match="same channels"):
        mamm.quality(x, x[:100, :1], x[:100])
    with pytest.raises(ValueError, match="same frames"):
        mamm.quality(x, x[:100], x[:90])
    d = mamm.patch_distances(x, patch=11)
    assert d.shape == (190, 190)
    np.testing.assert_array_equal(d, d.T)
    assert mamm.patch_distances(x, patch=11, loop=True).shape == (200, 200)


# --- align -----------------------------------------------------------------------------------


def test_align_defaults_come_from_the_cpp_struct():
    d = mamm.ALIGN_DEFAULTS
    assert d == {"alpha": 0.8, "lambda": 0.05, "epsilon": 1.0, "stages": 6, "rounds": 20, "patch": 11,
                 "normalize": "max", "iterations": 25, "loop": False, "schedule": "fast",
                 "library_budget": 4000, "precision": "auto", "threads": 0, "rank_x": 16, "rank_y": 32,
                 "pca_dims": 32,
                 "fps": 30.0, "trim": "auto", "range": None, "control_type": None, "control_fps": None,
                 "sigma": 2.0, "standardize": False, "control_range": None, "seconds": None,
                 "up": "auto", "foot_lock": True, "carry_root": True,
                 "plant_glides": True, "speed_limit": 1.2}
    doc = mamm.align.__doc__
    for key in d:
        assert re.search(rf"^  {'lam .lambda.' if key == 'lambda' else key}: ", doc, re.M), key
    # Every option is a keyword argument (lam for lambda); an unknown one is a TypeError.
    with pytest.raises(TypeError, match="unexpected keyword argument 'speed'"):
        mamm.align(np.zeros((30, 3)), np.zeros(30), speed=2)


def test_align_output_plan_and_report(clip, aligned):
    out, plan, report = aligned
    assert isinstance(out, mamm.Motion)
    assert (out.frames, out.fps, out.joint_names, out.parents) == (60, 30.0, clip.joint_names, clip.parents)
    np.testing.assert_array_equal(out.offsets, clip.offsets)
    trimmed = report["inputs"]["leading_frames_dropped"]
    assert trimmed == 1  # the clip starts with a T-pose frame
    assert plan.shape == (60 - 11 + 1, 688 - trimmed - 11 + 1)
    np.testing.assert_allclose(plan.sum(1), 1 / plan.shape[0], rtol=1e-9)
    assert plan.min() >= 0

    assert {"status", "message", "inputs", "options", "keyframes", "stages", "seconds", "gw_evaluations",
            "quality", "output", "features"} <= set(report)
    assert report["status"] == "success"
    options = report["options"]
    for key, value in mamm.ALIGN_DEFAULTS.items():
        expected = FAST[key] if key in FAST else value
        if key == "precision":
            expected = "single"  # what "auto" means for the fast schedule
        if key == "threads":
            expected = min(os.cpu_count() or 1, 8)  # what 0 (one per core) resolved to
        assert options[key] == expected, key
    assert (options["fps"], options["trim"]) == (30.0, "auto")
    assert report["inputs"]["frames_used"] == 688 - trimmed
    assert report["inputs"]["control_type"] == "wave"
    assert report["keyframes"] == {"soft": 0, "hard": 0, "negative": 0}
    assert len(report["stages"]) == 2
    last = report["stages"][-1]
    assert (last["frames_x"], last["frames_y"]) == (688 - trimmed, 60)
    assert (last["patches_y"], last["patches_x"]) == plan.shape
    assert last["solves"] == 4 and report["stages"][0]["solves"] == 5  # + the GW-only start
    for stage in report["stages"]:
        assert set(stage["losses"]) == {"gw", "w", "kl", "entropy", "objective"}
        assert all(math.isfinite(v) for v in stage["losses"].values())
        assert stage["seconds"] > 0
    assert report["seconds"] >= sum(s["seconds"] for s in report["stages"]) * 0.99
    assert report["gw_evaluations"] == 9 * 25
    assert [st["gw_evaluations"] for st in report["stages"]] == [5 * 25, 4 * 25]
    assert set(report["quality"]) == {"structure", "spread", "fidelity", "static", "jitter", "pops", "flips",
                                      "largest_turn_degrees", "height_outside", "foot_skate",
                                      "contact_share", "blend_worst_degrees", "foot_lock",
                                      "speed_limited_frames"}
    share = report["quality"]["contact_share"]
    assert set(share) == {"output", "original"} and all(0 < share[k] < 1 for k in share)
    assert report["quality"]["foot_lock"] is True and report["inputs"]["feet"]["legs"] == 2
    assert report["inputs"]["up"] == "y"
    f = report["features"]
    assert f["original"].shape == (688 - trimmed, 283)  # 4 + 9 x 31 (ALGORITHM.md section 1)
    assert f["control"].shape == (60, 1) and f["output"].shape == (60, 283)
    q = mamm.quality(f["original"], f["output"], f["control"])
    assert q == {k: report["quality"][k] for k in q}


def test_align_is_deterministic_and_takes_paths(clip, aligned, tmp_path):
    wave = tmp_path / "wave.csv"
    wave.write_text("\n".join(f"{v:.17g}" for v in sine(60, 20)) + "\n")
    out, plan, report = mamm.align(str(CLIP), wave, **FAST)
    np.testing.assert_array_equal(plan, aligned[1])
    np.testing.assert_array_equal(out.rotations, aligned[0].rotations)
    assert report["inputs"]["motion"] == str(CLIP) and report["inputs"]["control"] == str(wave)


def test_schedule_precision_and_threads(clip, aligned):
    # Any thread count gives the same bits; double precision differs only at rounding level.
    out2, plan2, report2 = mamm.align(clip, sine(60, 20), threads=2, **FAST)
    np.testing.assert_array_equal(plan2, aligned[1])
    assert report2["options"]["threads"] == 2
    outd, pland, reportd = mamm.align(clip, sine(60, 20), precision="double", **FAST)
    assert reportd["options"]["precision"] == "double"
    assert not np.array_equal(pland, aligned[1])
    np.testing.assert_allclose(pland, aligned[1], rtol=0, atol=1e-3 * pland.max())
    oute, plane, reporte = mamm.align(clip, sine(60, 20), schedule="exact", **FAST)
    assert reporte["options"]["schedule"] == "exact" and reporte["options"]["precision"] == "double"
    assert plane.shape == aligned[1].shape
    with pytest.raises(ValueError, match="^schedule: expected fast, exact or library, got 'quick'$"):
        mamm.align(clip, sine(60, 20), schedule="quick")
    with pytest.raises(ValueError, match="^precision: expected auto, single or double, got 'half'$"):
        mamm.align(clip, sine(60, 20), precision="half")
    with pytest.raises(ValueError, match=r"^threads: expected a whole number from 0 to 64, got 65$"):
        mamm.align(clip, sine(60, 20), threads=65, **FAST)


def test_hard_keyframe_holds(clip):
    out, _, report = mamm.align(clip, sine(60, 20), hard=[(30, 200)], **FAST)
    assert report["keyframes"]["hard"] == 1
    # Keyframe frames count the given motion's own frames (before trimming), like the CLI's file.
    # Every joint's local rotation is the original's; the root's global one only up to the
    # output's own heading (heading-invariant features: ALGORITHM.md section 1).
    assert same_rotation(out.rotations[30][1:], clip.rotations[200][1:]) < 1e-4


def test_invalid_options_raise_the_cpp_message(clip):
    with pytest.raises(ValueError, match=r"^alpha: expected a number from 0 to 1, got 2$"):
        mamm.align(clip, sine(60, 20), alpha=2)
    with pytest.raises(ValueError, match=r"^patch: expected an odd number, got 12$"):
        mamm.align(clip, sine(60, 20), patch=12)
    with pytest.raises(ValueError, match="^normalize: expected max or mean, got 'median'$"):
        mamm.align(clip, sine(60, 20), normalize="median")
    with pytest.raises(ValueError, match="^control: the control's values give NaN or infinity$"):
        mamm.align(clip, np.full(60, np.nan), **FAST)
    with pytest.raises(ValueError, match=r"^control: too short: 5 frames at 30 fps \(0.133333 s\), need at least 12 \(two patches of 11\)$"):
        mamm.align(clip, sine(5, 20), **FAST)
    with pytest.raises(ValueError, match="^keyframes: hard keyframe 1: control frame 99 is outside the control's frames 0..59$"):
        mamm.align(clip, sine(60, 20), hard=[(99, 200)], **FAST)
    with pytest.raises(ValueError, match="1-D .frames. or 2-D"):
        mamm.align(clip, np.zeros((60, 2, 2)), **FAST)
    with pytest.raises(ValueError, match="^trim: expected auto, none or a frame count"):
        mamm.align(clip, sine(60, 20), trim="some")
    with pytest.raises(TypeError):
        mamm.align(clip, sine(60, 20), 0.5)  # options are keyword-only


def test_progress_and_cancellation(clip):
    seen = []

    def record(p):
        assert isinstance(p, mamm.Progress)
        seen.append((p.stage, p.round, p.fraction))

    mamm.align(clip, sine(40, 20), stages=2, rounds=2, progress=record)
    fractions = [f for _, _, f in seen]
    assert len(seen) == 2 * 2 + 1
    assert all(0 <= f <= 1 for f in fractions) and fractions == sorted(fractions)
    assert fractions[-1] == 1.0
    assert seen[0][:2] == (0, -1)  # the GW-only start

    calls = []
    with pytest.raises(mamm.Cancelled):
        mamm.align(clip, sine(40, 20), **FAST, progress=lambda p: calls.append(p) or False)
    assert len(calls) == 1

    def broken(p):
        raise ZeroDivisionError("from the callback")

    with pytest.raises(ZeroDivisionError, match="from the callback"):
        mamm.align(clip, sine(40, 20), **FAST, progress=broken)


def test_soft_and_negative_keyframes(clip):
    out, plan, report = mamm.align(clip, sine(60, 20), soft=[(10, 300), ([0.5], 400, 2.0)],
                                   negative=[(100, 150)], **FAST)
    assert report["keyframes"] == {"soft": 2, "hard": 0, "negative": 1}
    assert out.frames == 60
    # Original frames 100..150 are working frames 99..149 (one frame trimmed); every patch of 11
    # frames that overlaps them is masked out of the plan.
    assert np.all(plan[:, 89:150] == 0) and plan[:, 150:].sum() > 0
    with pytest.raises(ValueError, match="^keyframes: soft keyframe 1: control value needs 1 finite numbers .got 2.$"):
        mamm.align(clip, sine(60, 20), soft=[([0.5, 1.0], 400)], **FAST)


def test_loop_with_a_keyframes_file(clip, tmp_path):
    keys = tmp_path / "keys.json"
    keys.write_text('{"hard": [{"control_frame": 30, "frame": 200}]}')
    out, plan, report = mamm.align(clip, sine(60, 20), loop=True, keyframes=str(keys), **FAST)
    assert report["options"]["loop"] is True and report["keyframes"]["hard"] == 1
    assert out.frames == 60 and plan.shape == (60, 688 - 1 - 11 + 1)  # circular output patches
    assert same_rotation(out.rotations[30][1:], clip.rotations[200][1:]) < 1e-4
    keys.write_text('{"hard": [{"control_frame": 30, "frame": 1.5}]}')
    with pytest.raises(mamm.IoError, match=str(keys)):
        mamm.align(clip, sine(60, 20), keyframes=str(keys), **FAST)


def test_motion_control(clip):
    # Another motion as the control: encoded with its own features, at its own rate.
    out, plan, report = mamm.align(clip, clip[300:400].resample(60), stages=1, rounds=2)
    assert report["inputs"]["control_type"] == "motion"
    assert report["inputs"]["control_dims"] == 283 and out.frames == 100
    with pytest.raises(ValueError, match="control_fps does not apply"):
        mamm.align(clip, clip[300:400], control_fps=60)
