# SPDX-License-Identifier: Apache-2.0
# tools/bench/quality_suite.sh: suite.json -> suite.md.
def f(x; n): if x == null then "–" else (x * pow(10; n) | round / pow(10; n) | tostring) end;
def pct(x): if x == null then "–" else f(x * 100; 4) end;
def four(c; k; g): [c.decoded, c.uniform, c.paper, c.default] | map(if . == null then "–" else (.[k] | g) end) | join(" / ");
def yn(b): if b == null then "–" elif b then "yes" else "**no**" end;
def flag(x; lim): if x == null then "–" elif x > 1e6 then "**inf**" elif x > lim then "**\(f(x; 3))**" else f(x; 3) end;
"# meshpost quality suite (issue 19)\n",
"Run \(.date) with `\(.binary)` (\(.version))\(if .tools != .binary then ", measured by `\(.tools)`" else "" end); \(.summary.cases) cases, \(.jobs) in parallel, \(.samples) compare samples per direction; wall time \(.wall_seconds | round) s. Paper-adaptive = `meshpost refine \(if .paper_flags == "" then "(no flags: today the defaults are the paper rules)" else .paper_flags end)`, uniform = `meshpost refine \(.uniform_flags)`, default = `meshpost refine IN -o OUT`.\(if (.missing_models | length) > 0 then " Missing models: \(.missing_models | join(", "))." else "" end)\n",
"**Default refine, criterion 1 (no harm: RMS <= 1.02x and Hausdorff <= 1.05x decoded):** \(.summary.no_harm_violations | length) of \(.summary.cases) cases violate it\(if (.summary.no_harm_violations | length) > 0 then " (" + (.summary.no_harm_violations | join(", ")) + ")" else "" end). Paper-adaptive violates it on \(.summary.paper_no_harm_violations), uniform MBS on \(.summary.uniform_no_harm_violations).",
"**Criterion 2 (mean normal deviation below decoded's):** \(.summary.normals_not_better | length) cases miss it\(if (.summary.normals_not_better | length) > 0 then " (" + (.summary.normals_not_better | join(", ")) + ")" else "" end)\(if (.summary.normals_equal // [] | length) > 0 then "; on \(.summary.normals_equal | length) it is equal (\(.summary.normals_equal | join(", ")))" else "" end).",
"**Criterion 3 (smooth cases: >= 90 % of uniform's RMS gain with <= 60 % of its faces):** missed on \(.summary.saving_missed | length) of \(.summary.saving_cases) smooth cases where uniform improves.\(if .summary.failed > 0 then "\n\n**\(.summary.failed) cases failed to run** (see their log.txt)." else "" end)\n",
"Values are decoded / uniform MBS / paper-adaptive / default. RMS and Hausdorff: symmetric, % of the original's bounding-box diagonal. Normal: mean angle between a sample's face and its closest face, degrees. The criterion columns are for the default refine.\n",
"| Case | Class | Faces | RMS % | Hausdorff % | Normal dev. (deg) | RMS / dec. | H / dec. | Normals better | Share of uniform RMS gain | Share of uniform faces |",
"|---|---|---|---|---|---|---:|---:|---|---:|---:|",
(.cases[] | . as $c |
    "| \(.id)\(if .status != "ok" then " (**\(.status)**)" else "" end) | \(.class) | \(four($c; "faces"; tostring)) | \(four($c; "rms_rel"; pct(.))) | \(four($c; "hausdorff_rel"; pct(.))) | \(four($c; "normal_mean_deg"; f(.; 2))) | \(flag(.criteria.rms_vs_decoded; 1.02)) | \(flag(.criteria.hausdorff_vs_decoded; 1.05)) | \(if .criteria.normals_equal == true then "equal" else yn(.criteria.normals_better) end) | \(if .class == "smooth" then f(.criteria.uniform_rms_gain_share; 3) else "" end) | \(if .class == "smooth" then f(.criteria.uniform_face_share; 3) else "" end) |")
,
"",
"## Hard-surface inputs refined as they are (criteria 4 and 5)\n",
"Measured by `meshpost quality-check INPUT REFINED` against the input itself; values are paper-adaptive / default, the criterion flags for the default. Limits: refined surface within 0.2 % of the diagonal, mean normal deviation <= 2 deg, part box growth <= 0.5 % of the part, >= 99 % of the input's hard-edge length still hard, texture sliding (95th percentile) <= 1e-3 UV units, new vertices of flat faces within 1e-6 of the diagonal of their plane.\n",
"**\(.summary.hard_violations | length) of \(.summary.hard_cases) hard-surface inputs fail a criterion with the default refine**\(if (.summary.hard_violations | length) > 0 then " (" + (.summary.hard_violations | join(", ")) + ")" else "" end).\n",
"| Input | Parts | Faces in / paper / default | Max distance % | Normal dev. (deg) | Part box growth % (worst part, default) | Hard edges kept % | UV sliding p95 / max | Flat faces: max dev. (x diag) |",
"|---|---:|---|---|---|---|---|---|---|",
(.hard[] | . as $h |
    def two(k; g): [$h.paper, $h.default] | map(if . == null then "–" else (.[k] | g) end) | join(" / ");
    def mark(b; s): if b == false then "**\(s)**" else s end;
    "| \(.id)\(if .status != "ok" then " (**\(.status)**)" else "" end) | \(.default.parts // "–") | \(.default.input.faces // "–") / \(two("refined"; .faces)) | \(mark(.criteria.within; two("refined_to_input_max_rel"; pct(.)))) | \(mark(.criteria.normals; two("normal_mean_deg"; f(.; 2)))) | \(mark(.criteria.growth; two("max_part_growth"; pct(.)))) (\(if (.default.worst_part // "") == "" then "–" else .default.worst_part end)) | \(mark(.criteria.hard_edges; two("hard_length_kept"; f(. * 100; 1)))) | \(mark(.criteria.uv; if (.default.uv_samples // 0) > 0 then "\(two("uv_p95"; f(.; 5))) ; \(two("uv_max"; f(.; 4)))" else "no UVs" end)) | \(mark(.criteria.flat; if (.default.flat_vertices // 0) > 0 then two("flat_max_rel"; tostring | if test("e") then (split("e") | "\(.[0][0:5])e\(.[1])") else .[0:8] end) else "none measured" end)) |")
