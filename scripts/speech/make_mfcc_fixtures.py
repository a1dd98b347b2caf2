"""Writes the front-end fixtures of crates/agir-speech/tests/fixtures: three small waveforms
and the values python_speech_features 0.6 and scipy's resample_poly compute for them.

    python3 -m venv /tmp/venv && /tmp/venv/bin/pip install numpy scipy python_speech_features
    /tmp/venv/bin/python scripts/speech/make_mfcc_fixtures.py

The Rust tests read only the stored values (`mfcc-reference.json.gz`), never this script.
"""
import gzip
import json
import os

import numpy
import scipy.io.wavfile
import scipy.signal
import python_speech_features as psf

OUT = os.path.join(os.path.dirname(__file__), "..", "..", "crates", "agir-speech", "tests", "fixtures")

THESIS = dict(samplerate=8000, winlen=0.025, winstep=0.01, numcep=20, nfilt=23, nfft=256,
              lowfreq=20, highfreq=3700, preemph=0.97, ceplifter=22, appendEnergy=True,
              winfunc=numpy.hamming)


def voice(rate, seconds, seed):
    """A vowel-like signal: harmonics of a gliding pitch shaped by three formants, noise, and
    50 ms of exact silence at the start (the zero-energy path)."""
    rng = numpy.random.default_rng(seed)
    n = int(rate * seconds)
    t = numpy.arange(n) / rate
    f0 = 110 + 70 * t / seconds
    phase = 2 * numpy.pi * numpy.cumsum(f0) / rate
    x = numpy.zeros(n)
    for h in range(1, 30):
        f = h * f0
        gain = sum(numpy.exp(-((f - fc) / bw) ** 2) for fc, bw in ((700, 150), (1200, 200), (2600, 300)))
        x += numpy.where(f < rate / 2, gain * numpy.sin(h * phase), 0.0)
    x = x / numpy.abs(x).max() * 9000 + rng.normal(0, 200, n)
    x[: int(0.05 * rate)] = 0
    return numpy.clip(numpy.round(x), -32768, 32767).astype(numpy.int16)


def kaldi_sliding_cmn(feats, window):
    """apply-cmvn-sliding --norm-vars=false --center=true --cmn-window=window, stated directly."""
    n = len(feats)
    out = numpy.empty_like(feats)
    for t in range(n):
        begin = t - window // 2
        end = begin + window
        if begin < 0:
            end -= begin
            begin = 0
        elif end > n:
            begin -= end - n
            end = n
        begin, end = max(begin, 0), min(end, n)
        out[t] = feats[t] - feats[begin:end].mean(axis=0)
    return out


def write_sphere(path, samples, rate):
    header = ("NIST_1A\n   1024\ndatabase_id -s5 TIMIT\nutterance_id -s8 fix_sa1\n"
              "channel_count -i 1\nsample_count -i %d\nsample_rate -i %d\nsample_n_bytes -i 2\n"
              "sample_byte_format -s2 10\nsample_sig_bits -i 16\nend_head\n" % (len(samples), rate))
    with open(path, "wb") as f:
        f.write(header.encode().ljust(1024, b" "))
        f.write(samples.astype(">i2").tobytes())  # big-endian, to exercise that path


def rows(a):
    return [[float(v) for v in r] for r in a]


def main():
    ref = {}
    x8 = voice(8000, 0.8, 1)
    scipy.io.wavfile.write(os.path.join(OUT, "voice8k.wav"), 8000, x8)
    m = psf.mfcc(x8.astype(float), **THESIS)
    ref["voice8k"] = {"mfcc": rows(m), "cmn300": rows(kaldi_sliding_cmn(m, 300)),
                      "cmn30": rows(kaldi_sliding_cmn(m, 30))}
    x16 = voice(16000, 0.5, 2)
    scipy.io.wavfile.write(os.path.join(OUT, "voice16k.wav"), 16000, x16)
    write_sphere(os.path.join(OUT, "voice16k.sph"), x16, 16000)
    y = scipy.signal.resample_poly(x16.astype(float), 1, 2)
    m = psf.mfcc(y, **THESIS)
    ref["voice16k"] = {"resampled": [float(v) for v in y], "mfcc": rows(m),
                       "cmn300": rows(kaldi_sliding_cmn(m, 300))}
    x22 = voice(22050, 0.1, 3).astype(float)
    ref["voice22k_to_16k"] = {"input": [float(v) for v in x22],
                              "resampled": [float(v) for v in scipy.signal.resample_poly(x22, 320, 441)]}
    with gzip.open(os.path.join(OUT, "mfcc-reference.json.gz"), "wt") as f:
        json.dump({"python_speech_features": "0.6", "scipy": scipy.__version__, "values": ref}, f)


if __name__ == "__main__":
    main()
