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


def cli_stream_lines(tmp_path, rows, *flags):
    """`mamm stream` (MAMM_CLI) on a wave of `rows`: (its stdout text, stderr)."""
    import os
    import subprocess
    cli = os.environ.get("MAMM_CLI")
    if not cli or not pathlib.Path(cli).exists():
        pytest.skip("MAMM_CLI (the mamm binary) not given")
    text = "".join("%.17g\n" % v for v in rows)  # exact: the stream is sensitive to rounding
    r = subprocess.run([cli, "stream", "--motion", str(CLIP), "--control-type", "wave", *flags],
                       input=text, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    return r.stdout, r.stderr


def streamed_motion(chunk, foot_lock, speed_limit=1.2):
    """Y streamed in chunks through mamm.Stream, each pull decoded: the decoded pieces (the
    speed limit as `mamm stream`'s default unless given)."""
    s = mamm.Stream(str(CLIP), foot_lock=foot_lock, speed_limit=speed_limit)
    assert s.foot_lock == foot_lock
    pieces = []
    for at in range(0, len(Y), chunk):
        s.push(Y[at:at + chunk])
        f = s.pull()
        if len(f):
            pieces.append(s.decode(f))
    s.finish()
    pieces.append(s.decode(s.pull()))
    return pieces


def test_foot_lock_gives_the_cli_streamed_lines(tmp_path):
    # mamm stream's stdout (the foot lock on by default) is, frame for frame, what mamm.Stream
    # with foot_lock=True decodes; --foot-lock off is foot_lock=False. Joint positions within
    # 1e-6 of the skeleton height (the CLI writes 6 decimals).
    for lock, flags in ((True, ()), (False, ("--foot-lock", "off"))):
        out, _ = cli_stream_lines(tmp_path, Y, *flags)
        head, lines = out.split("Frame Time:", 1)
        lines = lines.split("\n", 1)[1]
        count = lines.count("\n")
        assert count == len(Y)
        cli = mamm.parse_bvh(out.replace("Frames: 0\n", "Frames: %d\n" % count))
        pieces = streamed_motion(7, lock)
        py = np.concatenate([m.positions() for m in pieces])
        assert py.shape == cli.positions().shape
        err = np.abs(py - cli.positions()).max() / cli.rest_extent
        assert err <= 1e-6, (lock, err)
    # The lock moves the legs: the two Python outputs differ by more than the rounding.
    locked = np.concatenate([m.positions() for m in streamed_motion(len(Y), True)])
    free = np.concatenate([m.positions() for m in streamed_motion(len(Y), False)])
    assert np.abs(locked - free).max() / cli.rest_extent > 1e-3


def test_foot_lock_does_not_depend_on_the_chunking():
    a = np.concatenate([m.positions() for m in streamed_motion(1, True)])
    b = np.concatenate([m.positions() for m in streamed_motion(13, True)])
    assert np.array_equal(a, b)


def test_carried_values_are_blended_like_the_features():
    # Carrying the original's own features gives back the pulled features (the same plan rows),
    # with or without the foot lock's own carried contacts beside them.
    for lock in (False, True):
        s = mamm.Stream(str(CLIP), foot_lock=lock)
        s.carry(s.original_features[:, :3])
        assert s.original_contacts.shape[0] == s.original_features.shape[0]
        got, want = [], []
        for at in range(0, len(Y), 20):
            s.push(Y[at:at + 20])
            f = s.pull()
            c = s.pull_carried()
            assert c.shape == (len(f), 3)
            assert s.pull_carried().shape == (0, 3)  # taken
            got.append(c)
            want.append(f[:, :3])
        s.finish()
        f = s.pull()
        got.append(s.pull_carried())
        want.append(f[:, :3])
        np.testing.assert_allclose(np.concatenate(got), np.concatenate(want), atol=1e-12)
    plain = mamm.Stream(str(CLIP))
    plain.push(Y[:40])
    assert plain.pull_carried().shape[1] == 0
    with pytest.raises(ValueError, match="before the first push"):
        plain.carry(plain.original_contacts)
    fresh = mamm.Stream(str(CLIP))
    with pytest.raises(ValueError, match="one row per frame of the prepared original"):
        fresh.carry(np.zeros((5, 2)))
    with pytest.raises(ValueError, match="NaN or infinity"):
        fresh.carry(np.full(fresh.original_features.shape[0], np.nan))


def test_foot_lock_decode_takes_the_pulled_frames():
    s = mamm.Stream(str(CLIP), foot_lock=True)
    s.push(Y[:60])
    f = s.pull()
    assert len(f) > 0
    with pytest.raises(ValueError, match="takes the frames pull\\(\\) returned"):
        s.decode(np.concatenate([f, f]))


def mean_joint_steps(positions):
    """Per frame after the first, the mean over joints of the distance moved (file units)."""
    p = positions.reshape(len(positions), -1, 3)
    return np.linalg.norm(np.diff(p, axis=0), axis=2).mean(axis=1)


def test_speed_limit_gives_the_cli_streamed_lines_and_holds(tmp_path):
    # A tight limit (0.5x the original's fastest frame) so that frames are held back: the CLI's
    # streamed lines with --speed-limit 0.5 are what mamm.Stream(speed_limit=0.5) decodes, in
    # any chunking, and the fast frames are slower than without it.
    clip = mamm.read_bvh(str(CLIP))
    fastest = mean_joint_steps(clip.positions()[1:]).max()  # leading T-pose frame trimmed
    out, _ = cli_stream_lines(tmp_path, Y, "--foot-lock", "off", "--speed-limit", "0.5")
    count = out.split("Frame Time:", 1)[1].split("\n", 1)[1].count("\n")
    cli = mamm.parse_bvh(out.replace("Frames: 0\n", "Frames: %d\n" % count))
    held = np.concatenate([m.positions() for m in streamed_motion(7, False, 0.5)])
    assert np.abs(held - cli.positions()).max() / cli.rest_extent <= 1e-6
    again = np.concatenate([m.positions() for m in streamed_motion(1, False, 0.5)])
    assert np.array_equal(held, again)
    # Frames whose steps the limit could hold back are slower; where the root's ground travel
    # alone is faster than the limit (this take's jumps), the blend's pose is kept.
    free = np.concatenate([m.positions() for m in streamed_motion(7, False, 0.0)])
    fast = mean_joint_steps(free) > 0.5 * fastest
    assert fast.sum() >= 5
    assert np.abs(held - free).max() / cli.rest_extent > 1e-3
    limit = 0.5 * fastest * (1 + 1e-6)
    assert (mean_joint_steps(held)[fast] <= limit).sum() >= 5
    with pytest.raises(ValueError, match="speed_limit must be from 0 to 10"):
        mamm.Stream(str(CLIP), speed_limit=11)


def test_keyframes_hold_in_a_stream(tmp_path):
    # A hard key: output frames 95..105 are consecutive frames of the prepared original, exactly.
    s, _, out, _ = run(4, keyframes={"hard": [{"output_frame": 100, "original_frame": 300}]})
    X = s.original_features
    rows = [int(np.argmin(np.abs(X - out[t]).max(axis=1))) for t in range(95, 106)]
    assert all(np.abs(X[r] - out[t]).max() < 1e-12 for r, t in zip(rows, range(95, 106)))
    assert rows == list(range(rows[0], rows[0] + 11))
    # A soft key changes the motion; a file and a dict of the same keys give the same frames.
    soft = {"soft": [{"output_frame": 30, "original_frame": 140}]}
    _, _, plain, _ = run(4)
    _, _, keyed, _ = run(4, keyframes=soft)
    path = tmp_path / "keys.json"
    path.write_text('{"soft": [{"output_frame": 30, "original_frame": 140}]}')
    _, _, from_file, _ = run(4, keyframes=str(path))
    assert not np.array_equal(keyed, plain)
    assert np.array_equal(keyed, from_file)
    with pytest.raises(ValueError, match=r"keyframes\.soft\[0\]\.weight"):
        mamm.Stream(str(CLIP), keyframes={"soft": [{"output_frame": 30, "original_frame": 1,
                                                     "weight": -1}]})
    with pytest.raises(TypeError, match="keyframes must be"):
        mamm.Stream(str(CLIP), keyframes=[1, 2])
