# SPDX-License-Identifier: Apache-2.0
# tools/bench/quality_suite.sh: the issue-19 criteria per case, and the summary.
# Input: the case.json files, slurped. A distance that is 0 for the decoded mesh
# (a file refined against itself) is compared with an absolute slack of 1e-7 of
# the diagonal (sampling noise); its ratio is 1 when both are below that, else
# infinite (shown as "inf").
def ratio(a; b): if b > 1e-7 then a / b elif a <= 1e-7 then 1 else infinite end;
def no_harm(v; d): (v.rms_rel <= 1.02 * d.rms_rel + 1e-7) and
                   (v.hausdorff_rel <= 1.05 * d.hausdorff_rel + 1e-7);
def crit(c):
    if c.decoded == null or c.default == null then c + {criteria: null} else
    (c.decoded) as $d | (c.default) as $f | (c.uniform) as $u |
    c + {criteria: {
        rms_vs_decoded: ratio($f.rms_rel; $d.rms_rel),
        hausdorff_vs_decoded: ratio($f.hausdorff_rel; $d.hausdorff_rel),
        no_harm: no_harm($f; $d),
        normals_better: ($f.normal_mean_deg < $d.normal_mean_deg),
        normals_equal: (($f.normal_mean_deg - $d.normal_mean_deg) | fabs < 1e-6),
        uniform_rms_gain_share: (if $u != null and $u.rms_rel < $d.rms_rel
            then (($d.rms_rel - $f.rms_rel) / ($d.rms_rel - $u.rms_rel)) else null end),
        uniform_face_share: (if $u != null then ($f.faces / $u.faces) else null end),
        paper_no_harm: (if c.paper == null then null else no_harm(c.paper; $d) end),
        uniform_no_harm: (if $u == null then null else no_harm($u; $d) end)
    }} |
    .criteria.saving = (if c.class == "smooth" and .criteria.uniform_rms_gain_share != null
        then (.criteria.uniform_rms_gain_share >= 0.9 and .criteria.uniform_face_share <= 0.6)
        else null end)
    end;
# Criteria 4 and 5 for a hard-surface input refined as it is (quality-check JSON).
# Texture sliding is flagged above 1e-3 UV units at the 95th percentile (about
# 2 texels of a 2048-texel texture); flatness only where flat faces were measured.
def hard_crit(h):
    if h == null then null else {
        within: (h.refined_to_input_max_rel <= 0.002),
        normals: (h.normal_mean_deg <= 2),
        growth: (h.max_part_growth <= 0.005),
        hard_edges: (h.hard_length_kept >= 0.99),
        uv: (if h.uv_samples > 0 then h.uv_p95 <= 1e-3 else null end),
        flat: (if h.flat_vertices > 0 then h.flat_max_rel <= 1e-6 else null end)
    } | . + {all: ([.[] | select(. != null)] | all)} end;
(map(select(.kind != "hard")) | map(crit(.))) as $cases |
(map(select(.kind == "hard")) | map(. + {criteria: hard_crit(.default),
                                         paper_criteria: hard_crit(.paper)})) as $hard |
{date: $date, binary: $binary, tools: ($ARGS.named.tools // $binary), version: $version, paper_flags: $paper,
 uniform_flags: $uniform, jobs: $jobs, samples: $samples, wall_seconds: ($wall | tonumber),
 missing_models: ($missing | split(" ") | map(select(length > 0))),
 summary: {
    cases: ($cases | length),
    failed: ([$cases[], $hard[]] | map(select(.status != "ok")) | length),
    no_harm_violations: ($cases | map(select(.criteria != null and (.criteria.no_harm | not))) | map(.id)),
    normals_not_better: ($cases | map(select(.criteria != null and (.criteria.normals_better | not) and (.criteria.normals_equal | not))) | map(.id)),
    normals_equal: ($cases | map(select(.criteria != null and .criteria.normals_equal)) | map(.id)),
    saving_missed: ($cases | map(select(.criteria != null and .criteria.saving == false)) | map(.id)),
    saving_cases: ($cases | map(select(.criteria != null and .criteria.saving != null)) | length),
    paper_no_harm_violations: ($cases | map(select(.criteria != null and .criteria.paper_no_harm == false)) | length),
    uniform_no_harm_violations: ($cases | map(select(.criteria != null and .criteria.uniform_no_harm == false)) | length),
    hard_cases: ($hard | length),
    hard_violations: ($hard | map(select(.criteria != null and (.criteria.all | not))) | map(.id)),
    flat_violations: ([$hard[] | select(.criteria != null and .criteria.flat == false) | .id])
 },
 cases: $cases,
 hard: $hard}
