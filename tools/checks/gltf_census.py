#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
"""glTF census of issue #21: refine every glTF/GLB sample of ../shared/models with the
default options and compare what the input and the output hold.

For each sample it runs `meshpost refine IN -o OUT.glb` (plus the extra options given),
the Khronos validator (tools/checks/node/validate-gltf.mjs) on input and output,
tools/checks/node/gltf-census.mjs on input and output, and (plain output) three.js
(tools/checks/node/three-gltf-pose.mjs, animations at t = 1 s) on the output and on
`meshpost convert IN` (the unrefined reference), and prints either one JSON object
per sample (--json; the form tests/io/gltf/gltf_census_test.cpp reads) or a Markdown
table (the default; the form docs/gltf.md records).

Usage: tools/checks/gltf_census.py MESHPOST_BINARY [--models DIR] [--out DIR] [--json]
                                   [-- extra meshpost refine options]
Exit: 0 when every sample was refined and measured, 1 when one was not, 2 usage.
"""
import argparse
import json
import os
import subprocess
import sys
import tempfile
import time

HERE = os.path.dirname(os.path.abspath(__file__))
NODE_DIR = os.path.join(HERE, "node")
ROOT = os.path.dirname(os.path.dirname(HERE))

# The glTF samples of ../shared/models/MANIFEST.md.
SAMPLES = [
    "draco-testdata/Box_Draco.glb",
    "glTF-Sample-Assets/Box/glTF-Draco/Box.gltf",
    "glTF-Sample-Assets/Duck/glTF-Draco/Duck.gltf",
    "glTF-Sample-Assets/BrainStem/glTF-Draco/BrainStem.gltf",
    "glTF-Sample-Assets/CesiumMilkTruck/glTF-Draco/CesiumMilkTruck.gltf",
    "glTF-Sample-Assets/RiggedSimple/glTF-Draco/RiggedSimple.gltf",
    "glTF-Sample-Assets/MorphPrimitivesTest/glTF-Draco/MorphPrimitivesTest.gltf",
    "gltf-test-draco2017/2CylinderEngine/glTF-Draco/2CylinderEngine.gltf",
]

# The parts compared between input and output, in table order.
PARTS = ["meshes", "primitives", "nodes", "skins", "animations", "channels", "morphTargets",
         "cameras", "images", "textures", "samplers", "materials", "textureSlots"]


def node(script, path, *args):
    r = subprocess.run(["node", script, path, *args], cwd=NODE_DIR, capture_output=True,
                       text=True)
    out = r.stdout.strip().splitlines()
    if not out:
        raise RuntimeError(f"{script} {path}: exit {r.returncode}: {r.stderr.strip()}")
    return json.loads(out[-1])


def measure(meshpost, models, out_dir, sample, extra):
    src = os.path.join(models, sample)
    dst = os.path.join(out_dir, os.path.splitext(os.path.basename(sample))[0] + ".glb")
    t0 = time.monotonic()
    r = subprocess.run([meshpost, "refine", src, "-o", dst, *extra], capture_output=True,
                       text=True)
    seconds = time.monotonic() - t0
    rec = {"sample": sample, "exit": r.returncode, "seconds": round(seconds, 3),
           "warnings": [l for l in r.stderr.splitlines() if ": warning: " in l]}
    if r.returncode != 0:
        rec["stderr"] = r.stderr
        return rec
    rec["input"] = node("gltf-census.mjs", src)
    rec["output"] = node("gltf-census.mjs", dst)
    v = node("validate-gltf.mjs", dst)
    rec["validator"] = {"errors": v["errors"], "warnings": v["warnings"],
                        "codes": sorted({m["code"] for m in v["messages"]})}
    v = node("validate-gltf.mjs", src)
    rec["validator_input"] = {"errors": v["errors"], "warnings": v["warnings"],
                              "codes": sorted({m["code"] for m in v["messages"]})}
    if "--draco" not in extra:
        # three.js (GLTFLoader + AnimationMixer at t = 1 s) on the output and on the
        # unrefined conversion of the input (three.js in Node cannot decode the Draco input):
        # the same objects, and the posed bounding boxes within a fraction of the diagonal.
        ref = os.path.join(out_dir, os.path.splitext(os.path.basename(sample))[0] + ".ref.glb")
        c = subprocess.run([meshpost, "convert", src, "-o", ref], capture_output=True, text=True)
        if c.returncode == 0:
            rec["three"] = node("three-gltf-pose.mjs", dst)
            rec["three_reference"] = node("three-gltf-pose.mjs", ref)
            a, b = rec["three"], rec["three_reference"]
            if "bboxMin" in a and "bboxMin" in b:
                diag = sum((b["bboxMax"][k] - b["bboxMin"][k]) ** 2 for k in range(3)) ** 0.5
                dev = max(abs(a[m][k] - b[m][k]) for m in ("bboxMin", "bboxMax") for k in range(3))
                rec["pose_deviation"] = dev / diag if diag > 0 else 0.0
            if a.get("morphTargets", 0) > 0 or b.get("morphTargets", 0) > 0:
                # Morph targets in full (every influence 1), refined vs unrefined.
                a1 = node("three-gltf-pose.mjs", dst, "1", "1")
                b1 = node("three-gltf-pose.mjs", ref, "1", "1")
                rec["three_morph1"], rec["three_reference_morph1"] = a1, b1
                if "bboxMin" in a1 and "bboxMin" in b1:
                    diag = sum((b1["bboxMax"][k] - b1["bboxMin"][k]) ** 2
                               for k in range(3)) ** 0.5
                    dev = max(abs(a1[m][k] - b1[m][k]) for m in ("bboxMin", "bboxMax")
                              for k in range(3))
                    rec["pose_deviation_morph1"] = dev / diag if diag > 0 else 0.0
    rec["bytes_in"] = sum(os.path.getsize(os.path.join(os.path.dirname(src), f))
                          for f in os.listdir(os.path.dirname(src))
                          if f.endswith((".gltf", ".glb", ".bin")))
    rec["bytes_out"] = os.path.getsize(dst)
    return rec


def markdown(recs):
    head = ["sample", "validator E/W (input's)"] + [f"{p} in→out" for p in PARTS] + \
        ["vertices out / distinct", "ACMR out", "triangles in→out", "bytes out",
         "three.js posed bbox vs unrefined", "warnings"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for r in recs:
        name = os.path.splitext(os.path.basename(r["sample"]))[0]
        if r["exit"] != 0:
            lines.append(f"| {name} | refine failed (exit {r['exit']}) |")
            continue
        i, o, v = r["input"], r["output"], r["validator"]
        vi = r["validator_input"]
        cells = [name, f"{v['errors']}/{v['warnings']}" +
                 (f" ({', '.join(v['codes'])})" if v["codes"] else "") +
                 f" ({vi['errors']}/{vi['warnings']})"]
        for p in PARTS:
            cells.append(f"{i[p]}" if i[p] == o[p] else f"**{i[p]}→{o[p]}**")
        ratio = o["vertices"] / o["distinctTuples"] if o["distinctTuples"] else 0
        cells.append(f"{o['vertices']} / {o['distinctTuples']} ({ratio:.2f}x)")
        cells.append("–" if o.get("acmr") is None else f"{o['acmr']:.2f}")
        cells.append(f"{i['triangles']}→{o['triangles']}")
        cells.append(f"{r['bytes_out']:,}")
        pose = "–" if "pose_deviation" not in r else f"{100 * r['pose_deviation']:.2f} %"
        if "pose_deviation_morph1" in r:
            pose += f" (targets at 1: {100 * r['pose_deviation_morph1']:.2f} %)"
        cells.append(pose)
        cells.append(str(len(r["warnings"])))
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


def main():
    argv = sys.argv[1:]
    extra = []
    if "--" in argv:
        k = argv.index("--")
        argv, extra = argv[:k], argv[k + 1:]
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("meshpost")
    ap.add_argument("--models", default=os.path.join(ROOT, "..", "shared", "models"))
    ap.add_argument("--out")
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args(argv)
    out_dir = a.out or tempfile.mkdtemp(prefix="meshpost-census-")
    os.makedirs(out_dir, exist_ok=True)
    recs = []
    for s in SAMPLES:
        if not os.path.exists(os.path.join(a.models, s)):
            recs.append({"sample": s, "exit": -1, "absent": True})
            continue
        recs.append(measure(a.meshpost, a.models, out_dir, s, extra))
    if a.json:
        for r in recs:
            print(json.dumps(r))
    else:
        print(markdown([r for r in recs if not r.get("absent")]))
        for r in recs:
            for w in r.get("warnings", []):
                print("    " + w, file=sys.stderr)
    return 0 if all(r["exit"] == 0 or r.get("absent") for r in recs) else 1


if __name__ == "__main__":
    sys.exit(main())
