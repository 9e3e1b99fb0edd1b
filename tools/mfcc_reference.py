#!/usr/bin/python3
"""MFCC the way librosa 0.10 computes them by default, in plain numpy (no librosa, no scipy).

An independent reference for mamm's C++ MFCC (src/control/mfcc.cpp): the tests feed both the same
mono samples and compare every coefficient. Each step follows librosa 0.10's documented defaults:

  librosa.feature.mfcc(y=y, sr=22050, n_mfcc=40, hop_length=hop)
    = dct(power_to_db(melspectrogram(y, sr, n_fft=2048, hop_length=hop, power=2)), type 2, ortho)
  stft:            periodic Hann window, center=True, pad_mode='constant' (zeros), n_fft 2048
  melspectrogram:  |stft|^2, then librosa.filters.mel(sr, n_fft, n_mels=128, fmin=0,
                   fmax=sr/2, htk=False, norm='slaney')
  power_to_db:     10 log10(max(amin, S)) - 10 log10(max(amin, ref)), ref 1, amin 1e-10,
                   then max(., global max - top_db), top_db 80
  dct:             orthonormal DCT-II along the mel axis, first n_mfcc rows

Usage:
  mfcc_reference.py INPUT OUTPUT [--sr 22050] [--fps 30 | --hop N] [--n-mfcc 40] [--n-fft 2048]
                    [--n-mels 128] [--fmin 0] [--fmax NYQUIST] [--top-db 80] [--standardize]
  mfcc_reference.py --self-test

INPUT holds mono samples at --sr: .npy, .f64 (raw little-endian float64) or .f32/.raw (raw
little-endian float32). OUTPUT gets the #frames by #n_mfcc matrix (frames are rows, as in mamm;
librosa returns the transpose): .npy, or text (.csv) with one frame per line, 17 significant digits.
"""

import argparse
import sys

import numpy as np

# Slaney mel scale constants (librosa.hz_to_mel with htk=False).
F_MIN = 0.0
F_SP = 200.0 / 3
MIN_LOG_HZ = 1000.0
MIN_LOG_MEL = (MIN_LOG_HZ - F_MIN) / F_SP  # 15
LOGSTEP = np.log(6.4) / 27.0


def hz_to_mel(hz):
    hz = np.asanyarray(hz, dtype=np.float64)
    mels = (hz - F_MIN) / F_SP
    log_t = hz >= MIN_LOG_HZ
    mels = np.where(log_t, MIN_LOG_MEL + np.log(np.maximum(hz, MIN_LOG_HZ) / MIN_LOG_HZ) / LOGSTEP, mels)
    return mels


def mel_to_hz(mels):
    mels = np.asanyarray(mels, dtype=np.float64)
    freqs = F_MIN + F_SP * mels
    log_t = mels >= MIN_LOG_MEL
    return np.where(log_t, MIN_LOG_HZ * np.exp(LOGSTEP * (mels - MIN_LOG_MEL)), freqs)


def mel_filterbank(sr, n_fft, n_mels, fmin, fmax):
    """librosa.filters.mel(htk=False, norm='slaney'): #n_mels by #(1 + n_fft // 2)."""
    fftfreqs = np.fft.rfftfreq(n=n_fft, d=1.0 / sr)
    mel_f = mel_to_hz(np.linspace(hz_to_mel(fmin), hz_to_mel(fmax), n_mels + 2))
    fdiff = np.diff(mel_f)
    ramps = np.subtract.outer(mel_f, fftfreqs)
    weights = np.zeros((n_mels, 1 + n_fft // 2))
    for i in range(n_mels):
        lower = -ramps[i] / fdiff[i]
        upper = ramps[i + 2] / fdiff[i + 1]
        weights[i] = np.maximum(0, np.minimum(lower, upper))
    enorm = 2.0 / (mel_f[2:n_mels + 2] - mel_f[:n_mels])  # Slaney area normalisation
    return weights * enorm[:, np.newaxis]


def hann_periodic(n):
    """scipy.signal.get_window('hann', n, fftbins=True): the symmetric n+1 window minus its last point."""
    return 0.5 - 0.5 * np.cos(2.0 * np.pi * np.arange(n) / n)


def power_spectrogram(y, n_fft, hop):
    """|librosa.stft(y, n_fft, hop, window='hann', center=True, pad_mode='constant')|^2, bins by frames."""
    y_pad = np.pad(y, (n_fft // 2, n_fft // 2), mode="constant")
    n_frames = 1 + (len(y_pad) - n_fft) // hop
    window = hann_periodic(n_fft)
    idx = np.arange(n_fft)[np.newaxis, :] + hop * np.arange(n_frames)[:, np.newaxis]
    frames = y_pad[idx] * window  # frames by n_fft
    spec = np.fft.rfft(frames, n=n_fft, axis=1)
    return (np.abs(spec) ** 2).T


def power_to_db(s, ref=1.0, amin=1e-10, top_db=80.0):
    log_spec = 10.0 * np.log10(np.maximum(amin, s))
    log_spec -= 10.0 * np.log10(np.maximum(amin, ref))
    if top_db is not None and top_db > 0:
        log_spec = np.maximum(log_spec, log_spec.max() - top_db)
    return log_spec


def dct2_ortho_matrix(n, n_out):
    """Rows of the orthonormal DCT-II (scipy.fftpack.dct(type=2, norm='ortho')): #n_out by #n."""
    k = np.arange(n_out)[:, np.newaxis]
    j = np.arange(n)[np.newaxis, :]
    d = np.cos(np.pi * k * (2 * j + 1) / (2.0 * n)) * np.sqrt(2.0 / n)
    d[0] /= np.sqrt(2.0)
    return d


def mfcc(y, sr=22050, hop=735, n_mfcc=40, n_fft=2048, n_mels=128, fmin=0.0, fmax=None, top_db=80.0,
         standardize=False):
    """#frames by #n_mfcc MFCC of mono `y` (librosa's result transposed)."""
    if fmax is None or fmax <= 0:
        fmax = sr / 2.0
    y = np.asarray(y, dtype=np.float64)
    if not np.all(np.isfinite(y)):
        raise ValueError("audio buffer is not finite everywhere")
    mel = mel_filterbank(sr, n_fft, n_mels, fmin, fmax) @ power_spectrogram(y, n_fft, hop)
    s_db = power_to_db(mel, top_db=top_db)
    out = (dct2_ortho_matrix(n_mels, n_mfcc) @ s_db).T
    if standardize:
        out = out - out.mean(axis=0)
        sd = np.sqrt((out ** 2).mean(axis=0))
        scale = np.maximum(1.0, np.abs(out).max(axis=0))
        ok = sd > 1e-12 * scale
        out[:, ok] /= sd[ok]
        out[:, ~ok] = 0.0
    return out


def read_samples(path):
    if path.endswith(".npy"):
        return np.load(path).astype(np.float64).ravel()
    if path.endswith(".f64"):
        return np.fromfile(path, dtype="<f8")
    return np.fromfile(path, dtype="<f4").astype(np.float64)


def write_matrix(path, m):
    if path.endswith(".npy"):
        np.save(path, m)
    else:
        np.savetxt(path, m, fmt="%.17g", delimiter=",")


def dct2_ortho_fft(x):
    """Orthonormal DCT-II of each column via an FFT of the even extension (an independent route)."""
    n = x.shape[0]
    v = np.concatenate([x, x[::-1]], axis=0)
    f = np.fft.fft(v, axis=0)[:n]
    k = np.arange(n)[:, np.newaxis]
    y = np.real(f * np.exp(-1j * np.pi * k / (2 * n))) / 2.0
    y *= np.sqrt(2.0 / n)
    y[0] /= np.sqrt(2.0)
    return y


def self_test():
    fails = []

    def check(cond, what):
        if not cond:
            fails.append(what)

    # Mel scale: values from librosa's documentation and the scale's definition.
    check(abs(hz_to_mel(1000.0) - 15.0) < 1e-12, "hz_to_mel(1000) == 15")
    check(abs(hz_to_mel(60.0) - 0.9) < 1e-12, "hz_to_mel(60) == 0.9 (librosa docs)")
    check(abs(hz_to_mel(440.0) - 6.6) < 1e-12, "hz_to_mel(440) == 6.6")
    check(abs(hz_to_mel(6400.0) - 42.0) < 1e-9, "hz_to_mel(6400) == 15 + 27")
    f = np.array([0.0, 50.0, 999.0, 1000.0, 1001.0, 8000.0, 11025.0])
    check(np.allclose(mel_to_hz(hz_to_mel(f)), f, rtol=1e-13, atol=1e-10), "mel_to_hz inverts hz_to_mel")
    # Filterbank: librosa.filters.mel(sr=22050, n_fft=2048) docs show 0.016 at [0, 1].
    w = mel_filterbank(22050, 2048, 128, 0.0, 11025.0)
    check(w.shape == (128, 1025), "filterbank shape 128 x 1025")
    check(abs(w[0, 1] - 0.016) < 5e-4, "filterbank[0, 1] ~ 0.016 (librosa docs), got %r" % w[0, 1])
    check(np.all(w.max(axis=1) > 0), "no empty mel band")
    check(np.all(w >= 0), "weights are non-negative")
    # Window: periodic Hann, w[0] = 0, w[n/2] = 1, symmetric about n/2.
    h = hann_periodic(2048)
    check(h[0] == 0.0 and abs(h[1024] - 1.0) < 1e-15, "periodic Hann endpoints")
    check(np.allclose(h[1:], h[1:][::-1], atol=1e-15), "periodic Hann symmetric about n/2")
    # DCT: orthonormal, and equal to the FFT route.
    d = dct2_ortho_matrix(128, 128)
    check(np.allclose(d @ d.T, np.eye(128), atol=1e-12), "DCT-II matrix orthonormal")
    x = np.random.default_rng(0).standard_normal((128, 5))
    check(np.allclose(d @ x, dct2_ortho_fft(x), atol=1e-10), "DCT-II matrix == FFT route")
    # Frame counts: 1 + len // hop with center=True.
    for n in (0, 1, 734, 735, 736, 2048, 22050):
        m = mfcc(np.zeros(n), hop=735)
        check(m.shape == (1 + n // 735, 40), "frame count for %d samples" % n)
    # Silence: every mel cell at amin (-100 dB), so c0 = -100 sqrt(128) and the rest 0.
    m = mfcc(np.zeros(22050))
    check(np.allclose(m[:, 0], -100.0 * np.sqrt(128)) and np.allclose(m[:, 1:], 0.0, atol=1e-9), "silence")
    # Parseval on one frame: the power spectrum sums to the windowed frame's energy (rfft halves).
    y = np.random.default_rng(1).standard_normal(5000)
    p = power_spectrogram(y, 2048, 735)
    fr = np.pad(y, 1024)[735 * 3: 735 * 3 + 2048] * h
    e = (p[0, 3] + 2 * p[1:1024, 3].sum() + p[1024, 3]) / 2048
    check(abs(e - (fr ** 2).sum()) < 1e-8 * e, "Parseval on frame 3")
    # Cross-checks with scipy when it happens to be installed (librosa calls these functions).
    try:
        import scipy.fftpack
        import scipy.signal
        check(np.allclose(scipy.signal.get_window("hann", 2048, fftbins=True), h, atol=1e-15),
              "scipy get_window('hann', fftbins=True)")
        check(np.allclose(scipy.fftpack.dct(x, type=2, norm="ortho", axis=0), d @ x, atol=1e-10),
              "scipy.fftpack.dct(type=2, norm='ortho')")
        print("mfcc_reference: scipy cross-checks run")
    except ImportError:
        print("mfcc_reference: scipy not installed, its cross-checks skipped")
    for what in fails:
        print("FAIL:", what)
    print("mfcc_reference self-test: %s" % ("ok" if not fails else "%d failure(s)" % len(fails)))
    return 1 if fails else 0


def main(argv):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("input", nargs="?")
    ap.add_argument("output", nargs="?")
    ap.add_argument("--self-test", action="store_true", help="check the pieces against known values")
    ap.add_argument("--sr", type=float, default=22050.0)
    ap.add_argument("--fps", type=float, default=30.0)
    ap.add_argument("--hop", type=int, default=0, help="samples between frames (default round(sr / fps))")
    ap.add_argument("--n-mfcc", type=int, default=40)
    ap.add_argument("--n-fft", type=int, default=2048)
    ap.add_argument("--n-mels", type=int, default=128)
    ap.add_argument("--fmin", type=float, default=0.0)
    ap.add_argument("--fmax", type=float, default=0.0, help="0 for sr / 2")
    ap.add_argument("--top-db", type=float, default=80.0)
    ap.add_argument("--standardize", action="store_true")
    a = ap.parse_args(argv)
    if a.self_test:
        return self_test()
    if not a.input or not a.output:
        ap.error("INPUT and OUTPUT are required (or --self-test)")
    hop = a.hop if a.hop > 0 else int(np.floor(a.sr / a.fps + 0.5))  # half away from zero, as C++ std::round
    m = mfcc(read_samples(a.input), sr=a.sr, hop=hop, n_mfcc=a.n_mfcc, n_fft=a.n_fft, n_mels=a.n_mels,
             fmin=a.fmin, fmax=a.fmax, top_db=a.top_db, standardize=a.standardize)
    write_matrix(a.output, m)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
