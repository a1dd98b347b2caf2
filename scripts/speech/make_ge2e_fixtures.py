"""Writes crates/agir-speech/tests/fixtures/ge2e-reference.json.gz: what Resemblyzer 0.1.4
(librosa's mel spectrogram, its torch VoiceEncoder with the pretrained weights) computes for
the committed waveform voice16k.wav.

    python3 -m venv /tmp/venv && /tmp/venv/bin/pip install torch librosa resemblyzer --no-deps \
        && /tmp/venv/bin/pip install numpy scipy soundfile audioread numba lazy_loader soxr \
           decorator joblib pooch msgpack scikit-learn typing_extensions
    /tmp/venv/bin/python scripts/speech/make_ge2e_fixtures.py

(webrtcvad, which Resemblyzer imports for its silence trimming, is stubbed: the fixtures do
not use it.) The Rust tests read only the stored values, never this script.
"""
import gzip
import json
import os
import sys
import types

import numpy
import scipy.io.wavfile

sys.modules.setdefault("webrtcvad", types.ModuleType("webrtcvad"))
import scipy.ndimage
sys.modules.setdefault("scipy.ndimage.morphology", scipy.ndimage)
import librosa  # noqa: E402
import torch  # noqa: E402
from resemblyzer import VoiceEncoder, audio  # noqa: E402

OUT = os.path.join(os.path.dirname(__file__), "..", "..", "crates", "agir-speech", "tests", "fixtures")


def main():
    rate, clip = scipy.io.wavfile.read(os.path.join(OUT, "voice16k.wav"))
    assert rate == 16000
    enc = VoiceEncoder(device="cpu", verbose=False)
    as_float = lambda x: x.astype(numpy.float32) / 32768.0
    wav = audio.normalize_volume(as_float(clip), -30, increase_only=True)
    mel = audio.wav_to_mel_spectrogram(wav)
    segment = (10, 40)
    with torch.no_grad():
        seg = enc(torch.from_numpy(mel[None, segment[0]:segment[1]])).numpy()[0]
    long = audio.normalize_volume(as_float(numpy.tile(clip, 4)), -30, increase_only=True)
    _, mel_slices = enc.compute_partial_slices(len(long), 1.3, 0.75)
    utt = enc.embed_utterance(long)
    ref = {
        "librosa": librosa.__version__,
        "mel": [[float(v) for v in row] for row in mel],
        "segment": list(segment),
        "segment_embedding": [float(v) for v in seg],
        "tiles": 4,
        "partials": [[int(s.start), int(s.stop)] for s in mel_slices],
        "utterance_embedding": [float(v) for v in utt],
    }
    with gzip.open(os.path.join(OUT, "ge2e-reference.json.gz"), "wt") as f:
        json.dump(ref, f)
    print("frames", len(mel), "partials", ref["partials"])


if __name__ == "__main__":
    main()
