#!/usr/bin/env python3
"""Fetch the GE2E speaker encoder's weights (Resemblyzer 0.1.4, Apache-2.0) and convert them
to safetensors for `agir repro isr --encoder ge2e`.

Standard library only (no torch, no numpy): the wheel comes from PyPI, `pretrained.pt` (the
legacy, pre-zip torch pickle) is read by a restricted unpickler that only rebuilds tensors,
and the model's tensors are written as safetensors (F32, little endian).

    python3 scripts/speech/fetch_ge2e.py [--out PATH] [--wheel FILE]

PATH defaults to $AGIR_GE2E_WEIGHTS, else ~/.cache/agir/ge2e-resemblyzer-0.1.4.safetensors
(where agir looks by default). --wheel uses a downloaded wheel instead of fetching one.
"""
import argparse
import hashlib
import html
import io
import json
import os
import pickle
import re
import struct
import sys
import tempfile
import urllib.parse
import urllib.request
import zipfile

VERSION = "0.1.4"
WHEEL = f"Resemblyzer-{VERSION}-py3-none-any.whl"
MODEL_SHA256 = "39373b86598fa3da9fcddee6142382efe09777e8d37dc9c0561f41f0070f134e"
DEFAULT = os.path.join(os.path.expanduser("~"), ".cache", "agir", f"ge2e-resemblyzer-{VERSION}.safetensors")


def fetch_wheel():
    """The wheel from the package index's simple page (PIP_INDEX_URL, else PyPI), checked
    against the sha256 the index publishes with it."""
    index = os.environ.get("PIP_INDEX_URL", "https://pypi.org/simple").rstrip("/")
    page = urllib.request.urlopen(f"{index}/resemblyzer/").read().decode()
    for href in re.findall(r'href="([^"]+)"', page):
        url, _, fragment = html.unescape(href).partition("#")
        if url.rsplit("/", 1)[-1] == WHEEL:
            break
    else:
        sys.exit(f"{index}/resemblyzer/ lists no {WHEEL}")
    url = urllib.parse.urljoin(f"{index}/resemblyzer/", url)
    data = urllib.request.urlopen(url).read()
    want = fragment.partition("=")[2] if fragment.startswith("sha256=") else None
    if want and hashlib.sha256(data).hexdigest() != want:
        sys.exit(f"the downloaded {WHEEL} does not match the index's sha256")
    return data


class Storage:
    def __init__(self, key, dtype):
        self.key, self.dtype = key, dtype


class Tensor:
    def __init__(self, storage, offset, size, stride):
        self.storage, self.offset, self.size, self.stride = storage, offset, tuple(size), tuple(stride)


def rebuild_tensor(storage, offset, size, stride, *rest):
    return Tensor(storage, offset, size, stride)


class Restricted(pickle.Unpickler):
    """Rebuilds tensors and ordered dicts; refuses every other global."""

    def find_class(self, module, name):
        if (module, name) in {("torch._utils", "_rebuild_tensor_v2"), ("torch._utils", "_rebuild_tensor")}:
            return rebuild_tensor
        if module == "collections" and name == "OrderedDict":
            import collections
            return collections.OrderedDict
        if module == "torch" and name.endswith("Storage"):
            return name
        raise pickle.UnpicklingError(f"unexpected global {module}.{name} in the checkpoint")

    def persistent_load(self, pid):
        # ('storage', storage_type, key, location, numel[, view_metadata])
        return Storage(pid[2], pid[1])


def read_legacy(raw):
    f = io.BytesIO(raw)
    magic = pickle.load(f)
    if magic != 0x1950A86A20F9469CFC6C:
        sys.exit("pretrained.pt is not a legacy torch checkpoint")
    pickle.load(f)  # protocol version
    pickle.load(f)  # system info
    obj = Restricted(f).load()
    keys = pickle.load(f)
    blobs = {}
    for key in keys:
        (numel,) = struct.unpack("<q", f.read(8))
        blobs[key] = f.read(numel * 4)  # every tensor of this model is float32
    return obj, blobs


def tensor_bytes(t, blobs):
    if t.storage.dtype != "FloatStorage":
        sys.exit(f"unexpected storage {t.storage.dtype}")
    blob = blobs[t.storage.key]
    n = 1
    for s in t.size:
        n *= s
    # Contiguous row-major tensors only (checked), so a slice of the storage.
    expect, acc = [], 1
    for s in reversed(t.size):
        expect.insert(0, acc)
        acc *= s
    if n > 1 and tuple(expect) != t.stride:
        sys.exit("non-contiguous tensor in the checkpoint")
    return blob[t.offset * 4:(t.offset + n) * 4]


def write_safetensors(path, tensors):
    header, offset, parts = {}, 0, []
    for name in sorted(tensors):
        shape, data = tensors[name]
        header[name] = {"dtype": "F32", "shape": list(shape), "data_offsets": [offset, offset + len(data)]}
        offset += len(data)
        parts.append(data)
    header["__metadata__"] = {"source": f"resemblyzer {VERSION} pretrained.pt (Apache-2.0)"}
    h = json.dumps(header, separators=(",", ":")).encode()
    h += b" " * (-len(h) % 8)
    os.makedirs(os.path.dirname(os.path.abspath(path)), exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=os.path.dirname(os.path.abspath(path)))
    with os.fdopen(fd, "wb") as out:
        out.write(struct.pack("<Q", len(h)))
        out.write(h)
        for p in parts:
            out.write(p)
    os.chmod(tmp, 0o644)
    os.replace(tmp, path)


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default=os.environ.get("AGIR_GE2E_WEIGHTS", DEFAULT))
    ap.add_argument("--wheel", help="a downloaded Resemblyzer 0.1.4 wheel")
    args = ap.parse_args()
    wheel = open(args.wheel, "rb").read() if args.wheel else fetch_wheel()
    raw = zipfile.ZipFile(io.BytesIO(wheel)).read("resemblyzer/pretrained.pt")
    if hashlib.sha256(raw).hexdigest() != MODEL_SHA256:
        sys.exit("resemblyzer/pretrained.pt is not the expected file (sha256 differs)")
    obj, blobs = read_legacy(raw)
    state = obj["model_state"]
    tensors = {name: (t.size, tensor_bytes(t, blobs)) for name, t in state.items()}
    write_safetensors(args.out, tensors)
    print(f"wrote {args.out}: {len(tensors)} tensors")


if __name__ == "__main__":
    main()
