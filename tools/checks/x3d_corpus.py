#!/usr/bin/env python3
# SPDX-License-Identifier: Apache-2.0
"""Runs `meshpost refine` (defaults) over the real VRML/X3D files of ../shared/models and
prints one row per file: the exit code, the surface geometry nodes written in the input,
the shapes meshpost read and refined, and whether tovrmlx3d (Debian view3dscene) re-reads
the output with no warning that the input itself does not raise.

    tools/checks/x3d_corpus.py [--meshpost build/release/src/meshpost] [--out DIR] [--markdown]
                        [--to wrl|x3dv|x3d] [--summary]

`--to` writes every output in that encoding instead of the input's own (VRML97 output
drops X3D-only nodes and fields, XML output converts kept classic nodes, ...), so the
tovrmlx3d column measures the conversions too. `--summary` prints only the totals.

"geometry nodes" counts IndexedFaceSet and the X3D triangle/quad set nodes as written in
the text (comments stripped): a PROTO body counts once, PROTO instances and Inline files
are not expanded, a USE is not counted. tovrmlx3d warnings are compared after their
positions (line/column) and directories are removed, so a moved line or a temporary
output directory is not a new warning.

The GoogleTest X3dCorpus.* (tests/io/x3d/corpus_test.cpp) asserts the same things for
every file; this script is the readable table (docs/vrml.md records it).
"""
import argparse
import gzip
import json
import os
import re
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
MODELS = ROOT.parent / "shared" / "models"
GEOMETRY = ("IndexedFaceSet", "IndexedTriangleSet", "IndexedTriangleStripSet",
            "IndexedTriangleFanSet", "TriangleSet", "TriangleStripSet", "TriangleFanSet",
            "IndexedQuadSet", "QuadSet")
# Files that are not well-formed (the corpus MANIFEST says why); they must fail cleanly.
BROKEN = ("broken/", "ElevationGrid_Large.x3db")
# broken/double_def.wrl is legal VRML97 (the later DEF wins): it must be read.
NOT_BROKEN = ("double_def.wrl",)
EXTENSIONS = (".wrl", ".wrz", ".wrl.gz", ".x3d", ".x3d.gz", ".x3dz", ".x3dv", ".x3dv.gz",
              ".x3dvz", ".x3db")


def corpus_files():
    out = []
    for sub in ("vrml-x3d-corpus", "castle-engine-demo-models", "assimp-testmodels/WRL"):
        d = MODELS / sub
        if not d.is_dir():
            continue
        for p in sorted(d.rglob("*")):
            if p.is_file() and p.name.lower().endswith(EXTENSIONS):
                out.append(p)
    return out


def text_of(path):
    data = path.read_bytes()
    if data[:2] == b"\x1f\x8b":
        data = gzip.decompress(data)
    return data.decode("utf-8", "replace")


def count_geometry(text):
    if text.lstrip("\ufeff \t\r\n").startswith("<"):
        text = re.sub(r"<!--.*?-->", "", text, flags=re.S)
        return sum(len(re.findall(r"<%s[\s/>]" % g, text)) for g in GEOMETRY)
    # Classic: drop strings and comments, then count `Type {`.
    text = re.sub(r'"(?:[^"\\]|\\.)*"|#[^\n]*', " ", text)
    return sum(len(re.findall(r"\b%s\s*\{" % g, text)) for g in GEOMETRY)


def output_name(path):
    n = path.name.lower()
    for ext, out in ((".x3d.gz", ".x3d"), (".x3dz", ".x3d"), (".x3dv.gz", ".x3dv"),
                     (".x3dvz", ".x3dv"), (".wrl.gz", ".wrl"), (".wrz", ".wrl"),
                     (".x3db", ".x3d")):
        if n.endswith(ext):
            return path.name[: -len(ext)] + out
    stem, ext = os.path.splitext(path.name)
    return stem + ext.lower()


def normalize_warning(line):
    line = re.sub(r"line \d+ column \d+", "line L column C", line)
    line = re.sub(r"file://[^\"' ]*/", "file://", line)
    line = re.sub(r"(?<![\w.])/[^\"' ]*/", "", line)
    return line.strip()


def tovrmlx3d_warnings(path):
    try:
        r = subprocess.run(["tovrmlx3d", str(path)], stdout=subprocess.DEVNULL,
                           stderr=subprocess.PIPE, timeout=300)
    except FileNotFoundError:
        return None
    lines = [normalize_warning(x) for x in r.stderr.decode("utf-8", "replace").splitlines()]
    lines = [x for x in lines if x]
    if r.returncode != 0:
        lines.append("(exit status %d)" % r.returncode)
    return lines


def run_file(meshpost, path, out_dir, to=None):
    out = out_dir / output_name(path)
    if to:
        out = out.with_suffix("." + to)
    report = out_dir / (out.name + ".json")
    cmd = [meshpost, "refine", str(path), "-o", str(out), "--report", str(report)]
    r = subprocess.run(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, timeout=900)
    row = {"file": str(path.relative_to(MODELS)), "exit": r.returncode,
           "broken": any(b in str(path) for b in BROKEN)
           and not any(b in str(path) for b in NOT_BROKEN), "geometry": None,
           "shapes": None, "refined": None, "kept_notes": 0, "new_warnings": None,
           "input_warnings": None, "output_exists": out.exists(),
           "stderr": r.stderr.decode("utf-8", "replace").strip().splitlines()[-1:]}
    try:
        row["geometry"] = count_geometry(text_of(path))
    except (OSError, ValueError):
        pass
    if report.exists():
        f = json.loads(report.read_text())["files"][0]
        row["shapes"] = len(f["shapes"])
        row["refined"] = sum(1 for s in f["shapes"] if s["refined"])
        row["kept_notes"] = sum(1 for d in f["diagnostics"]
                                if "not refined" in d["message"] or "not expanded" in d["message"]
                                or "unrefined" in d["message"])
    if r.returncode == 0 and out.exists():
        before = tovrmlx3d_warnings(path)
        after = tovrmlx3d_warnings(out)
        if before is not None and after is not None:
            row["input_warnings"] = len(before)
            row["new_warnings"] = [w for w in after if w not in set(before)]
    return row


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--meshpost", default=str(ROOT / "build/release/src/meshpost"))
    ap.add_argument("--out", help="keep the outputs in this directory")
    ap.add_argument("--markdown", action="store_true", help="a Markdown table")
    ap.add_argument("--json", help="write the rows as JSON to this file")
    ap.add_argument("--to", choices=("wrl", "x3dv", "x3d"), help="output encoding")
    ap.add_argument("--summary", action="store_true", help="only the totals")
    a = ap.parse_args()
    files = corpus_files()
    if not files:
        print("no VRML/X3D files under", MODELS)
        return 0
    tmp = None
    if a.out:
        out_dir = Path(a.out)
        out_dir.mkdir(parents=True, exist_ok=True)
    else:
        tmp = tempfile.TemporaryDirectory(prefix="meshpost-corpus-")
        out_dir = Path(tmp.name)
    rows = []
    for i, p in enumerate(files):
        d = out_dir / str(i)
        d.mkdir(exist_ok=True)
        rows.append(run_file(a.meshpost, p, d, a.to))
    if a.json:
        Path(a.json).write_text(json.dumps(rows, indent=1))
    sep = " | " if a.markdown else "  "
    head = ["file", "exit", "geom", "shapes", "refined", "kept", "tovrml in", "new warnings"]
    if a.summary:
        pass
    elif a.markdown:
        print("| " + " | ".join(head) + " |")
        print("|" + "---|" * len(head))
    else:
        print(sep.join(head))

    def cell(v):
        return "-" if v is None else str(v)

    for r in [] if a.summary else rows:
        nw = r["new_warnings"]
        nws = "-" if nw is None else (str(len(nw)) + (": " + nw[0][:90] if nw else ""))
        if r["exit"] != 0:
            nws = ("broken, " if r["broken"] else "") + (r["stderr"][0][:100] if r["stderr"] else "")
            nws = nws.replace("|", "/")
        cells = [r["file"], str(r["exit"]), cell(r["geometry"]), cell(r["shapes"]),
                 cell(r["refined"]), str(r["kept_notes"]), cell(r["input_warnings"]), nws]
        print(("| " if a.markdown else "") + sep.join(cells) + (" |" if a.markdown else ""))
    good = [r for r in rows if not r["broken"]]
    fail = [r for r in good if r["exit"] != 0]
    bad_fail = [r for r in rows if r["broken"] and (r["exit"] == 0 or r["output_exists"])]
    none = [r for r in good if r["exit"] == 0 and r["geometry"] and not r["refined"]]
    part = [r for r in good if r["exit"] == 0 and r["geometry"] and r["refined"]
            and r["refined"] < r["geometry"]]
    warn = [r for r in good if r["new_warnings"]]
    print()
    print("files: %d (%d well-formed, %d broken)" % (len(rows), len(good), len(rows) - len(good)))
    print("well-formed files that fail: %d" % len(fail))
    print("broken files accepted or leaving output: %d" % len(bad_fail))
    print("files with geometry nodes but nothing refined: %d" % len(none))
    print("files with fewer shapes refined than geometry nodes written: %d" % len(part))
    print("outputs on which tovrmlx3d raises a new warning: %d" % len(warn))
    print("new tovrmlx3d warnings on outputs, in all: %d"
          % sum(len(r["new_warnings"]) for r in good if r["new_warnings"]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
