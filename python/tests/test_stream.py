"""mamm.Stream: control frames pushed as they arrive, final output frames pulled.

On the bundled CMU take 01_01 (data/cmu_01_01_30fps.bvh) with a 150-frame sine.
    PYTHONPATH=build/ci/python /usr/bin/python3 -m pytest -q python/tests/test_stream.py
"""
import pathlib

import numpy as np
import pytest

import mamm

CLIP = pathlib.Path(__file__).resolve().parents[2] / "data" / "cmu_01_01_30fps.bvh"
Y = np.sin(2 * np.pi * np.arange(150) / 40)


def run(chunk, **kw):
    """Streams Y in chunks, pulling after every push: (output, [(received, frames pulled)])."""
    s = mamm.Stream(str(CLIP), **kw)
    parts, log = [], []
    for at in range(0, len(Y), chunk):
        s.push(Y[at:at + chunk])
        p = s.pull()
        parts.append(p)
        log.append((s.received, len(p)))
    s.finish()
    parts.append(s.pull())
    return s, parts, np.concatenate(parts), log


def test_chunking_gives_the_same_bytes_and_frames_leave_within_the_lookahead():
    s1, parts, out1, log = run(1)
    _, _, out7, _ = run(7)
    _, _, out_all, _ = run(len(Y))
    assert out1.shape == (150, s1.original_features.shape[1])
    assert np.array_equal(out1, out7) and np.array_equal(out1, out_all)
    assert s1.lookahead == 15 and s1.hop == 5 and s1.emitted == 150
    emitted = 0
    for received, n in log:
        emitted += n
        # every frame whose control arrived lookahead frames ago is final
        assert emitted >= received - s1.lookahead, (received, emitted)


def test_pulled_frames_decode_without_jumps_at_the_seams_and_follow_the_sine():
    s = mamm.Stream(str(CLIP), latency=1.0)
    assert s.lookahead == 30
    pieces, features = [], []
    for at in range(0, len(Y), 10):
        s.push(Y[at:at + 10].reshape(-1, 1))
        f = s.pull()
        features.append(f)
        if len(f):
            pieces.append(s.decode(f))
    s.finish()
    features.append(s.pull())
    pieces.append(s.decode(features[-1]))
    assert s.pull().shape[0] == 0  # nothing left after the last pull
    assert sum(m.frames for m in pieces) == 150
    root = np.concatenate([np.asarray(m.translations)[:, :3] for m in pieces])
    steps = np.linalg.norm(np.diff(root, axis=0), axis=1)
    seams = np.cumsum([m.frames for m in pieces])[:-1] - 1  # step from a piece's last frame
    inside = np.delete(steps, seams)
    # The heading and ground position continue across pieces: a seam's step is an ordinary step.
    assert steps[seams].max() <= 1.5 * inside.max()
    period = mamm.dominant_period(np.concatenate(features)[:, :4])
    assert abs(period - 40) <= 4


def test_bad_input_raises_the_library_message():
    s = mamm.Stream(str(CLIP))
    s.push(np.zeros((3, 2)))
    with pytest.raises(ValueError, match="control frame 3 has 3 values, expected 2"):
        s.push(np.zeros((1, 3)))
    short = mamm.Stream(str(CLIP))
    short.push(Y[:8])
    with pytest.raises(ValueError, match="fewer than two patches of 11"):
        short.finish()
    with pytest.raises(ValueError, match="hop must be from 1 to the lookahead"):
        mamm.Stream(str(CLIP), latency=0.2, hop=10)
    with pytest.raises(TypeError, match="motion must be a mamm.Motion"):
        mamm.Stream(3)
