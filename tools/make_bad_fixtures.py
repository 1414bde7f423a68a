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

    # glTF JSON: one triangle, its buffer as a data: URI; then one fault per file.
    import base64
    pos = struct.pack("<9f", 0, 0, 0, 1, 0, 0, 0, 1, 0)
    idx = struct.pack("<3H", 0, 1, 2) + b"\0\0"
    data = pos + idx

    def base():
        return {
            "asset": {"version": "2.0", "generator": "meshpost tools/make_bad_fixtures.py"},
            "scene": 0, "scenes": [{"nodes": [0]}], "nodes": [{"mesh": 0}],
            "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1}]}],
            "accessors": [
                {"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3",
                 "min": [0, 0, 0], "max": [1, 1, 0]},
                {"bufferView": 1, "componentType": 5123, "count": 3, "type": "SCALAR"}],
            "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 36},
                            {"buffer": 0, "byteOffset": 36, "byteLength": 6}],
            "buffers": [{"byteLength": len(data), "uri": "data:application/octet-stream;base64,"
                         + base64.b64encode(data).decode()}],
        }

    def gltf(name, edit):
        doc = base()
        edit(doc)
        write(name, (json.dumps(doc, indent=1) + "\n").encode())

    def deep(d):
        x = []
        for _ in range(200):
            x = [x]
        d["extras"] = x
    gltf("g3_deep_json.gltf", deep)
    gltf("g4_accessor_offset_overflow.gltf",
         lambda d: d["accessors"][0].update(byteOffset=18446744073709551000))
    gltf("g5_buffer_view_past_buffer.gltf", lambda d: d["bufferViews"][0].update(byteLength=4096))
    gltf("g6_index_past_vertices.gltf",
         lambda d: d["buffers"][0].update(uri="data:application/octet-stream;base64," +
                                          base64.b64encode(pos + struct.pack("<3H", 0, 1, 9) +
                                                           b"\0\0").decode()))
    gltf("g7_sparse_accessor.gltf", lambda d: d["accessors"][0].update(
        sparse={"count": 1, "indices": {"bufferView": 1, "componentType": 5123},
                "values": {"bufferView": 0}}))
    gltf("g8_uri_escapes_directory.gltf",
         lambda d: d["buffers"][0].update(uri="../../etc/passwd"))
    gltf("g9_unknown_required_extension.gltf",
         lambda d: d.update(extensionsUsed=["EXT_made_up"], extensionsRequired=["EXT_made_up"]))

    def cycle(d):
        d["nodes"] = [{"children": [1]}, {"children": [0], "mesh": 0}]
    gltf("g10_node_cycle.gltf", cycle)

    # G1: a GLB whose header length is 8 bytes short of the file.
    g = bytearray(glb(plain))
    struct.pack_into("<I", g, 8, len(g) - 8)
    write("g1_glb_length_mismatch.glb", bytes(g))

    # D1, D2: a Draco file cut in half, and one that says it is bitstream version 9.9.
    drc = convert(tetra, ".drc")
    write("d1_truncated.drc", drc[: len(drc) // 2])
    v = bytearray(drc)
    v[5], v[6] = 9, 9
    write("d2_newer_version.drc", bytes(v))

    # Z2, Z4, Z7: a truncated gzip, trailing garbage, gzip inside gzip.
    z0 = gzip.compress(tetra.read_bytes(), mtime=0)
    write("z2_truncated.wrl.gz", z0[: len(z0) - 20])
    write("z4_trailing_garbage.wrl.gz", z0 + b"garbage")
    write("z7_gzip_in_gzip.wrl.gz", gzip.compress(z0, mtime=0))

    # Z3: two gzip members, each half of the file (accepted); Z8: gzip under a plain
    # .wrl name (sniffed by its magic bytes, not trusted by the extension).
    text = tetra.read_bytes()
    cut = len(text) // 2
    write("z3_concatenated_members.wrl.gz",
          gzip.compress(text[:cut], mtime=0) + gzip.compress(text[cut:], mtime=0))
    write("z8_gzip_named_wrl.wrl", z0)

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
