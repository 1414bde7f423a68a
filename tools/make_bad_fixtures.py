#!/usr/bin/env python3
"""Writes the binary files of fixtures/bad/ (the text ones are written by hand).

Each is a small, valid file written by meshpost from fixtures/wrl/tetra.wrl and
then broken in one way, for one class of ROBUSTNESS.md. fixtures/bad/CATALOGUE.tsv
says what meshpost must do with each; tests/catalogue_test.cpp checks it.

Usage: tools/make_bad_fixtures.py [path/to/meshpost]   (default build/release/src/meshpost)
"""
import gzip
import json
import struct
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
BAD = ROOT / "fixtures" / "bad"
CLI = sys.argv[1] if len(sys.argv) > 1 else str(ROOT / "build/release/src/meshpost")


def convert(src, suffix, *flags):
    with tempfile.TemporaryDirectory() as d:
        out = Path(d) / ("out" + suffix)
        subprocess.run([CLI, "convert", str(src), "-o", str(out), "-q", *flags], check=True)
        return out.read_bytes()


def glb_chunks(data):
    magic, version, length = struct.unpack_from("<4sII", data, 0)
    assert magic == b"glTF" and version == 2 and length == len(data)
    chunks, off = [], 12
    while off < len(data):
        n, kind = struct.unpack_from("<I4s", data, off)
        chunks.append((kind, data[off + 8 : off + 8 + n]))
        off += 8 + n
    return chunks


def glb(chunks):
    body = b"".join(struct.pack("<I4s", len(c), k) + c for k, c in chunks)
    return struct.pack("<4sII", b"glTF", 2, 12 + len(body)) + body


def json_chunk(doc):
    j = json.dumps(doc, separators=(",", ":")).encode()
    return j + b" " * (-len(j) % 4)


def write(name, data):
    (BAD / name).write_bytes(data)
    print(f"{name}: {len(data)} bytes")


def main():
    tetra = ROOT / "fixtures/wrl/tetra.wrl"
    plain = glb_chunks(convert(tetra, ".glb"))
    draco = glb_chunks(convert(tetra, ".glb", "--draco"))
    (jk, j), (bk, b) = plain
    assert jk == b"JSON" and bk == b"BIN\0"

    # G2: the BIN chunk first; and a second BIN chunk after the first.
    write("g2_bin_chunk_first.glb", glb([(bk, b), (jk, j)]))
    write("g2_two_bin_chunks.glb", glb([(jk, j), (bk, b), (bk, b)]))

    # G11: a KHR_draco_mesh_compression primitive whose mode is POINTS.
    doc = json.loads(draco[0][1])
    doc["meshes"][0]["primitives"][0]["mode"] = 0
    write("g11_draco_points_mode.glb", glb([(b"JSON", json_chunk(doc)), draco[1]]))

    # D5: the POSITION accessor of a Draco primitive says VEC2; the payload has 3 components.
    doc = json.loads(draco[0][1])
    pos = doc["meshes"][0]["primitives"][0]["attributes"]["POSITION"]
    doc["accessors"][pos]["type"] = "VEC2"
    doc["accessors"][pos].pop("min", None)
    doc["accessors"][pos].pop("max", None)
    write("d5_draco_accessor_components.glb", glb([(b"JSON", json_chunk(doc)), draco[1]]))

    # Z5: gzip members with a wrong CRC-32 and a wrong ISIZE (the last 8 bytes).
    z = bytearray(gzip.compress(tetra.read_bytes(), mtime=0))
    crc = bytearray(z)
    crc[-8] ^= 0xFF
    write("z5_bad_crc.wrl.gz", bytes(crc))
    isize = bytearray(z)
    isize[-4] ^= 0x01
    write("z5_bad_isize.wrl.gz", bytes(isize))


if __name__ == "__main__":
    main()
