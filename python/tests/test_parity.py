"""The CLI and the Python module give the same output (issue: one pipeline behind every front end).

Each case runs `mamm align` (the binary named by MAMM_CLI) and mamm.align on the same inputs and
options, and compares the two outputs' joint positions on every frame (forward kinematics, within
1e-9 of the skeleton height) and the reports' options and quality figures. Cases: a sketch with a
soft keyframe given as a canvas point, a waveform, labels, audio at 24 and 30 fps, another motion,
with hard and negative keyframes and --loop.
"""
import json
import os
import subprocess
from pathlib import Path

import numpy as np
import pytest

import mamm

REPO = Path(__file__).resolve().parents[2]
DATA = REPO / "data"
CLIP = DATA / "cmu_01_01_30fps.bvh"
CLI = os.environ.get("MAMM_CLI")
QUICK = {"stages": 2, "rounds": 3}

pytestmark = pytest.mark.skipif(not CLI or not Path(CLI).exists(), reason="MAMM_CLI (the mamm binary) not given")


def flags(options):
    out = []
    for k, v in options.items():
        flag = "--" + k.replace("_", "-")
        if v is True:
            out.append(flag)
        else:
            out += [flag, str(v)]
    return out


def cli_align(tmp_path, control, options, keyframes=None):
    out = tmp_path / "cli.bvh"
    report = tmp_path / "cli.json"
    args = [CLI, "align", "--motion", str(CLIP), "--control", str(control), "--out", str(out),
            "--report", str(report)] + flags(options)
    if keyframes is not None:
        kpath = tmp_path / "keys.json"
        kpath.write_text(json.dumps(keyframes))
        args += ["--keyframes", str(kpath)]
    r = subprocess.run(args, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    return mamm.read_bvh(out), json.loads(report.read_text())


def py_align(control, options, keyframes=None):
    kwargs = {("lam" if k == "lambda" else k): v for k, v in options.items()}
    out, _, report = mamm.align(str(CLIP), str(control), keyframes=keyframes, **kwargs)
    return out, report


def assert_same(tmp_path, control, options, keyframes=None):
    a, ra = cli_align(tmp_path, control, options, keyframes)
    b, rb = py_align(control, options, keyframes)
    assert a.frames == b.frames and a.fps == b.fps
    height = a.rest_extent
    # The CLI's BVH is written with 6 decimals; compare Python's output through the same writer.
    b_text = mamm.format_bvh(b)
    b = mamm.parse_bvh(b_text)
    assert (tmp_path / "cli.bvh").read_text() == b_text
    err = np.abs(a.positions() - b.positions()).max() / height
    assert err <= 1e-9, err
    assert ra["options"] == rb["options"]
    assert ra["inputs"] == rb["inputs"]
    assert ra["keyframes"] == rb["keyframes"]
    assert ra["quality"] == rb["quality"]
    return ra


def test_sketch_with_a_canvas_soft_keyframe_and_hard_keys(tmp_path):
    t = np.linspace(0, 4, 121)
    sketch = tmp_path / "circle.json"
    sketch.write_text(json.dumps({"points": [[300 + 120 * np.cos(2 * np.pi * x / 2), 200 + 120 * np.sin(2 * np.pi * x / 2), x]
                                             for x in t]}))
    keys = {"soft": [{"control": [420, 200], "original_frame": 100}],
            "hard": [{"output_frame": 60, "original_frame": 300}],
            "negative": [{"original_frames": [500, 560]}]}
    report = assert_same(tmp_path, sketch, QUICK, keys)
    assert report["keyframes"] == {"soft": 1, "hard": 1, "negative": 1}


def test_wave_with_loop(tmp_path):
    report = assert_same(tmp_path, DATA / "wave_chirp.json", {**QUICK, "loop": True, "seconds": 6})
    assert report["options"]["loop"] is True and report["output"]["frames"] == 180


def test_labels_with_negative_times(tmp_path):
    labels = tmp_path / "labels.txt"
    labels.write_text("walk:2s jump:30 walk:2s\n")
    assert_same(tmp_path, labels, QUICK, {"negative": [{"original_times": [5.0, 6.0]}]})


@pytest.mark.parametrize("fps", [24, 30])
def test_audio(tmp_path, fps):
    report = assert_same(tmp_path, DATA / "loop_compus.flac", {**QUICK, "fps": fps, "control_range": "0:6"})
    assert report["options"]["fps"] == fps and report["inputs"]["control_dims"] == 40


def test_motion_control_with_range_and_trim(tmp_path):
    assert_same(tmp_path, DATA / "cmu_01_03_30fps_12s.bvh", {**QUICK, "range": "1:15", "trim": 2, "alpha": 0.7})


def test_python_canvas_point_tuple_matches_the_file(tmp_path):
    # A soft keyframe given as a (canvas point, frame) tuple goes through the sketch's map too.
    t = np.linspace(0, 3, 91)
    sketch = tmp_path / "s.json"
    sketch.write_text(json.dumps({"points": [[100 * np.cos(x), 100 * np.sin(x), x] for x in t]}))
    a, _, _ = mamm.align(str(CLIP), str(sketch), soft=[(np.array([100.0, 0.0]), 120)], **QUICK)
    b, _, _ = mamm.align(str(CLIP), str(sketch), keyframes={"soft": [{"control": [100, 0], "original_frame": 120}]}, **QUICK)
    np.testing.assert_array_equal(a.positions(), b.positions())
