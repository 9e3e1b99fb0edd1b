"""mamm.align with a library of clips (issue 19, item 1): a list of paths, motions and folders on
one skeleton, provenance in the report, keyframes naming a clip, and the same BVH as `mamm align`
with repeated --motion.

On the two bundled CMU takes (data/cmu_01_01_30fps.bvh: 688 frames, data/cmu_01_03_30fps_12s.bvh:
360 frames; one skeleton). stages=2, rounds=4 keep the file to a few seconds.
    PYTHONPATH=build/ci/python MAMM_CLI=build/ci/apps/mamm/mamm /usr/bin/python3 -m pytest -q \
        python/tests/test_library.py
"""
import json
import os
import pathlib
import shutil
import subprocess

import numpy as np
import pytest

import mamm

DATA = pathlib.Path(__file__).resolve().parents[2] / "data"
HOPS = DATA / "cmu_01_01_30fps.bvh"
TAKE3 = DATA / "cmu_01_03_30fps_12s.bvh"
FAST = dict(stages=2, rounds=4)
LABELS = "a:40 b:40 a:40\n"


def labels_file(tmp_path):
    p = tmp_path / "labels.txt"
    p.write_text(LABELS)
    return p


def test_list_of_paths_reports_clips_and_provenance(tmp_path):
    out, plan, report = mamm.align([str(HOPS), str(TAKE3)], str(labels_file(tmp_path)), **FAST)
    clips = report["inputs"]["clips"]
    assert [c["motion"] for c in clips] == [str(HOPS), str(TAKE3)]
    assert [c["motion_frames"] for c in clips] == [688, 360]
    assert clips[0]["first_frame"] == 0
    assert clips[1]["first_frame"] == clips[0]["frames_used"]
    total = clips[0]["frames_used"] + clips[1]["frames_used"]
    assert report["inputs"]["frames_used"] == total
    assert report["features"]["original"].shape[0] == total
    # No plan column is a patch spanning the boundary: patches j with j < first <= j + patch - 1.
    patch = report["options"]["patch"]
    g = clips[1]["first_frame"]
    assert plan.shape[1] == total - patch + 1
    assert np.abs(plan[:, g - patch + 1:g]).sum() == 0.0
    assert plan[:, :g - patch + 1].sum() > 0 and plan[:, g:].sum() > 0
    # Provenance: a clip and a frame inside it for every output frame; shares sum to 1.
    prov = report["provenance"]
    assert len(prov["clip"]) == len(prov["frame"]) == len(prov["weight"]) == out.frames == 120
    for c, f, w in zip(prov["clip"], prov["frame"], prov["weight"]):
        assert c in (0, 1)
        assert 0 <= f < clips[c]["frames_used"]
        assert 0.5 <= w <= 1.0 + 1e-9  # the larger of two clips
    assert len(prov["share"]) == 2
    assert sum(prov["share"]) == pytest.approx(1.0, abs=1e-12)
    assert out.joint_names == mamm.read_bvh(str(HOPS)).joint_names


def test_folder_expands_in_name_order_and_mixes_with_motions(tmp_path):
    lib = tmp_path / "takes"
    lib.mkdir()
    shutil.copy(TAKE3, lib / "a_take3.bvh")
    shutil.copy(HOPS, lib / "b_hops.BVH")
    (lib / "notes.txt").write_text("not a motion\n")
    _, _, report = mamm.align(str(lib), str(labels_file(tmp_path)), **FAST)
    assert [pathlib.Path(c["motion"]).name for c in report["inputs"]["clips"]] == [
        "a_take3.bvh", "b_hops.BVH"]
    hops = mamm.read_bvh(str(HOPS))
    _, _, mixed = mamm.align([hops, str(lib)], str(labels_file(tmp_path)), **FAST)
    assert [c["motion"] for c in mixed["inputs"]["clips"]] == [
        "motion[0]", str(lib / "a_take3.bvh"), str(lib / "b_hops.BVH")]
    empty = tmp_path / "empty"
    empty.mkdir()
    with pytest.raises(mamm.IoError, match="the folder holds no .bvh file"):
        mamm.align([str(HOPS), str(empty)], str(labels_file(tmp_path)), **FAST)


def test_skeletons_must_match(tmp_path):
    hops = mamm.read_bvh(str(HOPS))
    names = list(hops.joint_names)
    names[3] = "Renamed"
    other = mamm.Motion(names, hops.parents, hops.offsets, hops.channels, hops.translations,
                        hops.rotations, hops.fps)
    with pytest.raises(ValueError, match=r"motion\[1\]: not the same skeleton as motion\[0\]: "
                       r"joint 3 is 'Renamed' here, '" + hops.joint_names[3] + r"' in motion\[0\]"):
        mamm.align([hops, other], str(labels_file(tmp_path)), **FAST)
    with pytest.raises(ValueError, match="the list of motions is empty"):
        mamm.align([], str(labels_file(tmp_path)), **FAST)


def test_keyframes_name_a_clip(tmp_path):
    keys = {"hard": [{"output_frame": 60, "clip": "cmu_01_03_30fps_12s.bvh", "original_frame": 100}]}
    out, _, report = mamm.align([str(HOPS), str(TAKE3)], str(labels_file(tmp_path)),
                                keyframes=keys, **FAST)
    clip = report["inputs"]["clips"][1]
    assert report["provenance"]["clip"][60] == 1
    frame = 100 - clip["leading_frames_dropped"]
    x = report["features"]["original"][clip["first_frame"] + frame]
    np.testing.assert_allclose(report["features"]["output"][60], x, atol=1e-9)
    with pytest.raises(ValueError, match=r'keyframes.hard\[0\]: needs "clip"'):
        mamm.align([str(HOPS), str(TAKE3)], str(labels_file(tmp_path)),
                   keyframes={"hard": [{"output_frame": 60, "original_frame": 100}]}, **FAST)
    with pytest.raises(ValueError, match="tuples count one motion's frames"):
        mamm.align([str(HOPS), str(TAKE3)], str(labels_file(tmp_path)), hard=[(60, 100)], **FAST)


CLI = os.environ.get("MAMM_CLI")


@pytest.mark.skipif(not CLI or not pathlib.Path(CLI).exists(), reason="MAMM_CLI not given")
def test_same_bvh_as_the_cli(tmp_path):
    control = labels_file(tmp_path)
    out = tmp_path / "cli.bvh"
    report = tmp_path / "cli.json"
    r = subprocess.run([CLI, "align", "--motion", str(HOPS), "--motion", str(TAKE3), "--control",
                        str(control), "--out", str(out), "--report", str(report), "--stages", "2",
                        "--rounds", "4"], capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert "a library of 2 clips on one skeleton" in r.stderr
    py_out, _, py_report = mamm.align([str(HOPS), str(TAKE3)], str(control), **FAST)
    assert out.read_text() == mamm.format_bvh(py_out)
    assert json.loads(report.read_text())["provenance"] == py_report["provenance"]


def _same_motion(a, b):
    return (a.frames == b.frames and np.array_equal(a.translations, b.translations)
            and np.array_equal(a.rotations, b.rotations))


def test_a_folder_is_cached_next_to_it_and_the_cache_gives_the_same_output(tmp_path):
    """cache="auto" (the default) writes FOLDER/.mamm-cache/library.mammcache and reads it back;
    the output and the original's features are the same bits as with cache="off"; a truncated
    cache gives one UserWarning naming it and the same output (docs/libraries.md)."""
    lib = tmp_path / "takes"
    lib.mkdir()
    shutil.copy(HOPS, lib / "a.bvh")
    shutil.copy(TAKE3, lib / "b.bvh")
    labels = str(labels_file(tmp_path))
    cache = lib / ".mamm-cache" / "library.mammcache"
    off, _, off_report = mamm.align(str(lib), labels, cache="off", **FAST)
    assert not (lib / ".mamm-cache").exists()
    first, _, first_report = mamm.align(str(lib), labels, **FAST)
    assert cache.is_file()
    written = cache.read_bytes()
    second, _, second_report = mamm.align(lib, labels, cache="auto", **FAST)
    assert cache.read_bytes() == written
    for out, report in ((first, first_report), (second, second_report)):
        assert _same_motion(out, off)
        assert np.array_equal(report["features"]["original"], off_report["features"]["original"])
    cache.write_bytes(written[:1000])
    with pytest.warns(UserWarning, match=str(cache) + ": not a usable library cache: truncated"):
        again, _, _ = mamm.align(str(lib), labels, **FAST)
    assert _same_motion(again, off)
    assert cache.read_bytes() == written


def test_a_named_cache_holds_a_list_of_paths_and_refuses_motions(tmp_path):
    labels = str(labels_file(tmp_path))
    named = tmp_path / "lib.mammcache"
    a, _, _ = mamm.align([str(HOPS), str(TAKE3)], labels, cache=named, **FAST)
    assert named.is_file()
    b, _, _ = mamm.align([str(HOPS), str(TAKE3)], labels, cache=str(named), **FAST)
    assert _same_motion(a, b)
    with pytest.raises(ValueError, match="a cache file holds a library read from files"):
        mamm.align([mamm.read_bvh(str(HOPS)), str(TAKE3)], labels, cache=str(named), **FAST)
    with pytest.raises(TypeError, match="cache must be 'auto', 'off' or the path of a cache file"):
        mamm.align(str(HOPS), labels, cache=3, **FAST)


def test_library_schedule_keeps_part_of_the_library_and_reports_it(tmp_path):
    # docs/libraries.md, "The library schedule": asked for by name, with a budget below the library.
    out, plan, report = mamm.align([str(HOPS), str(TAKE3)], str(labels_file(tmp_path)),
                                   schedule="library", library_budget=400, **FAST)
    assert report["schedule"] == "library"
    assert report["options"]["schedule"] == "library" and report["options"]["library_budget"] == 400
    lib = report["library_schedule"]
    assert not lib["automatic"]
    assert lib["library_frames"] == report["inputs"]["frames_used"]
    assert 400 <= lib["frames"] < lib["library_frames"]
    # The plan's columns are the selected sub-library's patches.
    assert plan.shape[1] == lib["frames"] - report["options"]["patch"] + 1
    # Provenance names the real clips and frames inside them.
    clips = report["inputs"]["clips"]
    prov = report["provenance"]
    assert len(prov["share"]) == 2 and abs(sum(prov["share"]) - 1.0) < 1e-9
    for c, f in zip(prov["clip"], prov["frame"]):
        assert 0 <= f < clips[c]["frames_used"]
    assert out.frames == len(prov["clip"])
