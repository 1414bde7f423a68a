// SPDX-License-Identifier: Apache-2.0
// glTF 2.0 / GLB output (plain or KHR_draco_mesh_compression) through
// draco::GltfEncoder and a draco::Scene built from the meshpost scene. The GLB it
// produces is then finished with nlohmann_json: asset.generator from
// WriteOptions (Draco hard-wires "draco_decoder"), copyright, bufferView targets,
// and, for .gltf, the BIN chunk moved to the side file "<stem>.bin".
//
// Per-corner channels are split into glTF vertices by mesh_to_draco: one vertex
// per unique (position, attribute indices) combination, no more. Plain meshes of
// float positions, normals, colours and texture coordinates reach GltfEncoder as
// placeholders, and fill_placeholders (gltf_direct.cpp) writes their accessors.
#include <draco/core/encoder_buffer.h>
#include <draco/io/gltf_encoder.h>
#include <draco/material/material.h>
#include <draco/mesh/mesh.h>
#include <draco/metadata/geometry_metadata.h>
#include <draco/scene/scene.h>

#include <algorithm>
#include <array>
#include <cctype>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <string>
#include <string_view>

#include "core/result_guard.h"
#include "core/scene_graph.h"
#include "io/draco/draco_convert.h"
#include "io/draco/draco_options.h"
#include "io/formats.h"
#include "io/gltf/glb.h"
#include "io/gltf/gltf_direct.h"
#include "io/gltf/gltf_json.h"
#include "io/gltf/gltf_uri.h"
#include "io/gltf/gpu_mesh.h"

namespace meshpost::detail {
namespace {

using json = nlohmann::json;

std::string num(std::uint64_t v) { return std::to_string(v); }

void loss(Diagnostics& d, const std::string& main_name, std::string msg) {
    d.push_back(Diagnostic{Diagnostic::Kind::Loss, "glTF output: " + std::move(msg),
                           SourceLocation{main_name}});
}

bool is_default_trs(const Transform& t) {
    return t.center == std::array<double, 3>{0, 0, 0} &&
           t.scale_orientation == std::array<double, 4>{0, 0, 0, 1};
}

// glTF wants unit NORMALs and integer JOINTS; mesh_to_draco gives float32 for
// every channel, and GltfEncoder writes float JOINTS not at all (leaving WEIGHTS
// without JOINTS, which the validator rejects).
struct GltfFit {
    // zero_normals: set to (0, 0, 1), no face with area uses them; zero_normals_fixed:
    // set to their faces' normal.
    std::size_t normalized = 0, zero_normals = 0, zero_normals_fixed = 0, joint_channels_lost = 0,
                weights_without_joints = 0;
};

// The area-weighted normal of the faces around each value of `att` (a NORMAL), for
// the values that are zero or not finite: glTF requires unit normals, and the
// faces' own are the best stand-in. Zero where no face with area uses the value.
std::vector<std::array<double, 3>> face_normals_of_values(const draco::Mesh& dm,
                                                          const draco::PointAttribute& att) {
    std::vector<std::array<double, 3>> sum(att.size(), {0, 0, 0});
    const draco::PointAttribute* pos = dm.GetNamedAttribute(draco::GeometryAttribute::POSITION);
    if (pos == nullptr || pos->data_type() != draco::DT_FLOAT32 || pos->num_components() != 3)
        return sum;
    for (draco::FaceIndex f(0); f < dm.num_faces(); ++f) {
        const auto& face = dm.face(f);
        std::array<std::array<float, 3>, 3> p;
        for (int k = 0; k < 3; ++k) pos->GetMappedValue(face[k], p[std::size_t(k)].data());
        const double u[3] = {p[1][0] - p[0][0], p[1][1] - p[0][1], p[1][2] - p[0][2]};
        const double w[3] = {p[2][0] - p[0][0], p[2][1] - p[0][1], p[2][2] - p[0][2]};
        const double n[3] = {u[1] * w[2] - u[2] * w[1], u[2] * w[0] - u[0] * w[2],
                             u[0] * w[1] - u[1] * w[0]};
        for (int k = 0; k < 3; ++k) {
            auto& acc = sum[att.mapped_index(face[k]).value()];
            for (int c = 0; c < 3; ++c) acc[std::size_t(c)] += n[c];
        }
    }
    return sum;
}

void fit_for_gltf(draco::Mesh& dm, GltfFit& fit) {
    using GA = draco::GeometryAttribute;
    for (int a = 0; a < dm.num_attributes(); ++a) {
        draco::PointAttribute* att = dm.attribute(a);
        if (att == nullptr || att->data_type() != draco::DT_FLOAT32) continue;
        const int comps = att->num_components();
        if (att->attribute_type() == GA::NORMAL && comps == 3) {
            std::vector<std::array<double, 3>> around;  // made on the first zero normal
            for (draco::AttributeValueIndex i(0); i < static_cast<std::uint32_t>(att->size());
                 ++i) {
                std::array<float, 3> v;
                att->GetValue(i, v.data());
                // The validator's test: the float sum of squares within 6e-7 of 1.
                const float s = v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
                if (std::fabs(s - 1.0f) <= 5e-7f) continue;
                const double len =
                    std::sqrt(double{v[0]} * v[0] + double{v[1]} * v[1] + double{v[2]} * v[2]);
                if (!(len > 0.0) || !std::isfinite(len)) {
                    if (around.empty()) around = face_normals_of_values(dm, *att);
                    const auto& fa = around[i.value()];
                    const double alen = std::sqrt(fa[0] * fa[0] + fa[1] * fa[1] + fa[2] * fa[2]);
                    if (!(alen > 0.0) || !std::isfinite(alen)) {
                        // No face with area uses it (an unreferenced vertex's, mostly):
                        // any unit vector draws the same.
                        v = {0, 0, 1};
                        att->SetAttributeValue(i, v.data());
                        ++fit.zero_normals;
                        continue;
                    }
                    for (int c = 0; c < 3; ++c)
                        v[std::size_t(c)] = static_cast<float>(fa[std::size_t(c)] / alen);
                    att->SetAttributeValue(i, v.data());
                    ++fit.zero_normals_fixed;
                    continue;
                }
                for (float& x : v) x = static_cast<float>(x / len);
                att->SetAttributeValue(i, v.data());
                ++fit.normalized;
            }
        } else if (att->attribute_type() == GA::JOINTS) {
            const std::size_t n = att->size() * static_cast<std::size_t>(comps);
            std::vector<float> f(n);
            for (draco::AttributeValueIndex i(0); i < static_cast<std::uint32_t>(att->size()); ++i)
                att->GetValue(i, f.data() + std::size_t{i.value()} * comps);
            bool integral = true;
            for (const float x : f)
                integral = integral && x >= 0 && x <= 65535 && x == std::floor(x);
            if (!integral) {
                ++fit.joint_channels_lost;
                continue;
            }
            draco::GeometryAttribute ga;
            ga.Init(GA::JOINTS, nullptr, static_cast<std::uint8_t>(comps), draco::DT_UINT16, false,
                    2 * comps, 0);
            auto joints = std::make_unique<draco::PointAttribute>(ga);
            joints->Reset(att->size());
            std::vector<std::uint16_t> u(static_cast<std::size_t>(comps));
            for (draco::AttributeValueIndex i(0); i < static_cast<std::uint32_t>(att->size());
                 ++i) {
                for (int c = 0; c < comps; ++c)
                    u[static_cast<std::size_t>(c)] =
                        static_cast<std::uint16_t>(f[std::size_t{i.value()} * comps + c]);
                joints->SetAttributeValue(i, u.data());
            }
            if (att->is_mapping_identity()) {
                joints->SetIdentityMapping();
            } else {
                joints->SetExplicitMapping(dm.num_points());
                for (draco::PointIndex p(0); p < dm.num_points(); ++p)
                    joints->SetPointMapEntry(p, att->mapped_index(p));
            }
            joints->set_unique_id(att->unique_id());
            dm.SetAttribute(a, std::move(joints));
        }
    }
    // WEIGHTS_n needs JOINTS_n (the validator's MESH_PRIMITIVE_JOINTS_WEIGHTS_MISMATCH):
    // the n-th weights go with the n-th joints, and when those are not written (none
    // there, or not integral above), the weights go too. The lost joints, those still
    // in float, are deleted here as well: GltfEncoder writes no JOINTS after a float one.
    std::vector<bool> joints_written;
    std::vector<int> drop;
    for (int a = 0; a < dm.num_attributes(); ++a) {
        const draco::PointAttribute* att = dm.attribute(a);
        if (att == nullptr || att->attribute_type() != GA::JOINTS) continue;
        joints_written.push_back(att->data_type() != draco::DT_FLOAT32);
        if (!joints_written.back()) drop.push_back(a);
    }
    std::size_t weights_dropped = 0;
    for (int a = 0, weights = 0; a < dm.num_attributes(); ++a) {
        const draco::PointAttribute* att = dm.attribute(a);
        if (att == nullptr || att->attribute_type() != GA::WEIGHTS) continue;
        const std::size_t n = static_cast<std::size_t>(weights++);
        if (n < joints_written.size() && joints_written[n]) continue;
        drop.push_back(a);
        ++weights_dropped;
    }
    std::sort(drop.begin(), drop.end());
    for (auto it = drop.rbegin(); it != drop.rend(); ++it) dm.DeleteAttribute(*it);
    fit.weights_without_joints += weights_dropped;
}

struct Built {
    draco::Scene scene;
    std::size_t triangle_meshes = 0;
    std::vector<std::string> group_names;                  ///< glTF mesh names, in mesh group order
    std::vector<std::vector<std::uint32_t>> group_shapes;  ///< shapes of each mesh group
    DirectOutput direct;  ///< meshes whose accessors are written by us
};

// Materials without their textures: write_material_textures adds the texture slots,
// textures, samplers and images to the JSON afterwards.
void build_materials(const Scene& in, draco::Scene& ds) {
    draco::MaterialLibrary& lib = ds.GetMaterialLibrary();
    for (std::size_t i = 0; i < in.materials.size(); ++i) {
        const Material& m = in.materials[i];
        draco::Material* dm = lib.MutableMaterial(static_cast<int>(i));
        dm->SetName(m.name);
        dm->SetColorFactor(
            draco::Vector4f(m.base_color[0], m.base_color[1], m.base_color[2], m.base_color[3]));
        dm->SetEmissiveFactor(draco::Vector3f(m.emissive[0], m.emissive[1], m.emissive[2]));
        dm->SetMetallicFactor(m.metallic);
        dm->SetRoughnessFactor(m.roughness);
        dm->SetDoubleSided(m.double_sided);
        dm->SetAlphaCutoff(m.alpha_cutoff);
        dm->SetTransparencyMode(m.alpha_mode == "BLEND"  ? draco::Material::TRANSPARENCY_BLEND
                                : m.alpha_mode == "MASK" ? draco::Material::TRANSPARENCY_MASK
                                                         : draco::Material::TRANSPARENCY_OPAQUE);
    }
}

Result<Built> build_scene(const Scene& in, const WriteOptions& options,
                          const std::string& main_name, Diagnostics& diags) {
    Built b;
    draco::Scene& ds = b.scene;
    build_materials(in, ds);
    const int default_material = static_cast<int>(in.materials.size());
    bool need_default = false;
    // Meshes: one per shape.
    std::size_t non_triangle = 0, empty = 0, normals_added = 0, morph_draco = 0;
    GltfFit fit;
    std::vector<std::uint32_t> mesh_of(in.shapes.size(), kInvalidIndex);  // shape -> Draco mesh
    const std::vector<bool> source_text = shapes_in_source_text(in);
    std::size_t in_source_text = 0;
    for (std::size_t i = 0; i < in.shapes.size(); ++i) {
        const Shape& s = in.shapes[i];
        if (source_text[i]) {  // inside PROTO text: only VRML/X3D writers put it back
            ++in_source_text;
            continue;
        }
        if (s.mesh.vertex_count() == 0) {  // a glTF accessor needs count >= 1
            ++empty;
            continue;
        }
        if (s.mode == PrimitiveMode::Lines) ++non_triangle;
        GpuMeshOptions gpu;
        gpu.add_normals = options.add_normals && s.mode == PrimitiveMode::Triangles;
        gpu.optimize_order = s.mode == PrimitiveMode::Triangles;
        Mesh prepared;
        if (needs_gpu_preparation(s.mesh, gpu)) {
            GpuMeshStats st;
            prepared = prepare_for_gpu(s.mesh, gpu, st);
            if (st.normals_added) ++normals_added;
        }
        const Mesh* mesh_ptr = needs_gpu_preparation(s.mesh, gpu) ? &prepared : &s.mesh;
        // Morph target deltas go into the Draco payload as generic attributes, which
        // glTF targets cannot be: not written with --draco (yet).
        Mesh without_targets;
        if (options.draco && s.mode == PrimitiveMode::Triangles && s.mesh.face_count() > 0 &&
            std::any_of(
                mesh_ptr->attributes.begin(), mesh_ptr->attributes.end(),
                [](const AttributeChannel& a) { return a.kind == AttributeKind::MorphDelta; })) {
            without_targets = *mesh_ptr;
            std::erase_if(without_targets.attributes, [](const AttributeChannel& a) {
                return a.kind == AttributeKind::MorphDelta;
            });
            mesh_ptr = &without_targets;
            ++morph_draco;
        }
        const Mesh& mesh = *mesh_ptr;
        ToDracoOptions to;
        to.weld_equal_values = true;  // indexed output: equal corners share a vertex
        MESHPOST_ASSIGN_OR_RETURN(std::unique_ptr<draco::Mesh> dm, mesh_to_draco(mesh, to));
        dm->SetName(s.name);
        fit_for_gltf(*dm, fit);
        for (int a = 0; a < dm->num_attributes(); ++a) {
            const draco::PointAttribute* att = dm->attribute(a);
            if (att->attribute_type() != draco::GeometryAttribute::GENERIC) continue;
            const draco::AttributeMetadata* md = dm->GetAttributeMetadataByAttributeId(a);
            std::string name;
            if (md && md->GetEntryString("name", &name)) {
                // glTF custom attributes must start with "_".
                if (!name.starts_with("_")) name = "_" + name;
                auto nmd = std::make_unique<draco::AttributeMetadata>();
                nmd->AddEntryString("name", name);
                nmd->AddEntryString(draco::GltfEncoder::kDracoMetadataGltfAttributeName, name);
                dm->metadata()->DeleteAttributeMetadataByUniqueId(
                    static_cast<std::int32_t>(att->unique_id()));
                dm->AddAttributeMetadata(a, std::move(nmd));
            }
        }
        if (options.draco && s.mode == PrimitiveMode::Triangles && s.mesh.face_count() > 0) {
            draco::DracoCompressionOptions co;
            co.compression_level = options.draco_compression_level;
            co.quantization_position.SetQuantizationBits(options.draco_position_bits);
            co.quantization_bits_normal = options.draco_normal_bits;
            co.quantization_bits_tex_coord = options.draco_texcoord_bits;
            co.quantization_bits_color = options.draco_color_bits;
            co.quantization_bits_generic = options.draco_generic_bits;
            co.quantization_bits_tangent = options.draco_normal_bits;
            co.quantization_bits_weight = options.draco_generic_bits;
            dm->SetCompressionEnabled(true);
            dm->SetCompressionOptions(co);
        }
        if (!options.draco && s.mode == PrimitiveMode::Triangles && directly_writable(*dm) &&
            b.direct.meshes.size() < (std::size_t{1} << 24)) {  // ids are exact floats
            const auto id = static_cast<std::uint32_t>(b.direct.meshes.size());
            std::unique_ptr<draco::Mesh> placeholder = write_placeholder(*dm, id, b.direct);
            b.direct.meshes.push_back(std::move(dm));
            dm = std::move(placeholder);
        }
        if (s.mode == PrimitiveMode::Triangles) ++b.triangle_meshes;
        mesh_of[i] = ds.AddMesh(std::move(dm)).value();
    }
    if (empty > 0)
        diags.push_back(
            {Diagnostic::Kind::Note,
             "glTF output: " + num(empty) + " empty shapes (no vertices) are not written",
             SourceLocation{main_name}});
    if (normals_added > 0)
        diags.push_back({Diagnostic::Kind::Note,
                         "glTF output: NORMAL computed for " + num(normals_added) +
                             (normals_added == 1 ? " triangle mesh that had none"
                                                 : " triangle meshes that had none") +
                             " (split at edges sharper than 50 "
                             "degrees; --no-normals leaves them out)",
                         SourceLocation{main_name}});
    if (fit.normalized > 0)
        diags.push_back({Diagnostic::Kind::Note,  // what the format needs, not a repair
                         "glTF output: " + num(fit.normalized) +
                             " normals were not of unit length and are written normalized "
                             "(glTF requires unit normals)",
                         SourceLocation{main_name}});
    if (const std::size_t zero = fit.zero_normals_fixed + fit.zero_normals; zero > 0) {
        // One repair, two outcomes: the faces' normal where faces with area use the
        // vertex, (0, 0, 1) where none does.
        std::string how;
        if (fit.zero_normals_fixed > 0)
            how = num(fit.zero_normals_fixed) + " written as the normal of the faces around them";
        if (fit.zero_normals > 0)
            how += (how.empty() ? "" : ", ") + num(fit.zero_normals) +
                   " where no face with area uses them as (0, 0, 1)";
        diags.push_back({Diagnostic::Kind::Repair,
                         "glTF output: " + num(zero) + " normals were zero or not finite: " + how +
                             " (glTF requires unit normals)",
                         SourceLocation{main_name}});
    }
    if (fit.joint_channels_lost > 0)
        loss(diags, main_name,
             num(fit.joint_channels_lost) +
                 " JOINTS channels hold values that are not joint indices (integers 0..65535) "
                 "and are not written");
    if (fit.weights_without_joints > 0)
        loss(diags, main_name,
             num(fit.weights_without_joints) +
                 " WEIGHTS channels have no JOINTS channel to go with and are not written "
                 "(glTF needs JOINTS_n beside WEIGHTS_n)");
    if (morph_draco > 0)
        loss(diags, main_name,
             "the morph targets of " + num(morph_draco) +
                 " primitives are not written with --draco (KHR_draco_mesh_compression output "
                 "does not carry morph targets yet)");
    if (non_triangle > 0)
        loss(diags, main_name,
             num(non_triangle) + " line shapes are written as points (their vertices only)");
    // Mesh groups: one per distinct shape list (nodes sharing a list share the glTF mesh).
    std::map<std::vector<std::uint32_t>, draco::MeshGroupIndex> groups;
    auto group_for = [&](const std::vector<std::uint32_t>& shapes,
                         const std::string& name) -> Result<draco::MeshGroupIndex> {
        if (const auto it = groups.find(shapes); it != groups.end()) return it->second;
        bool any = false;
        for (const std::uint32_t s : shapes)
            any = any || (s < in.shapes.size() && mesh_of[s] != kInvalidIndex);
        if (!any) return draco::kInvalidMeshGroupIndex;
        const draco::MeshGroupIndex gi = ds.AddMeshGroup();
        draco::MeshGroup* g = ds.GetMeshGroup(gi);
        g->SetName(name);
        b.group_names.push_back(name);
        b.group_shapes.push_back(shapes);
        for (const std::uint32_t s : shapes) {
            if (s >= in.shapes.size())
                return make_error(ErrorCode::InvalidMesh,
                                  "a node uses shape " + num(s) + " of " + num(in.shapes.size()),
                                  SourceLocation{main_name});
            if (mesh_of[s] == kInvalidIndex) continue;
            int mat = in.shapes[s].material;
            if (mat < 0 || mat >= default_material) {
                mat = default_material;
                need_default = true;
            }
            g->AddMeshInstance(draco::MeshGroup::MeshInstance(draco::MeshIndex(mesh_of[s]), mat));
        }
        groups.emplace(shapes, gi);
        return gi;
    };
    // Nodes.
    std::vector<int> parents(in.nodes.size(), 0);
    for (const Node& n : in.nodes)
        for (const std::uint32_t c : n.children) {
            if (c >= in.nodes.size())
                return make_error(ErrorCode::InvalidMesh,
                                  "node child " + num(c) + " of " + num(in.nodes.size()),
                                  SourceLocation{main_name});
            ++parents[c];
        }
    for (std::size_t i = 0; i < in.nodes.size(); ++i)
        if (parents[i] > 1)
            return make_error(ErrorCode::InvalidMesh,
                              "node " + num(i) + " has " + num(parents[i]) +
                                  " parents; glTF nodes have one (share the shapes instead)",
                              SourceLocation{main_name});
    std::size_t verbatim = 0;
    for (std::size_t i = 0; i < in.nodes.size(); ++i) {
        const Node& n = in.nodes[i];
        const draco::SceneNodeIndex ni = ds.AddNode();
        draco::SceneNode* dn = ds.GetNode(ni);
        dn->SetName(n.name);
        if (n.verbatim) ++verbatim;
        draco::TrsMatrix trs;
        const Transform& t = n.transform;
        if (t.matrix || !is_default_trs(t)) {
            const auto m = t.to_matrix();
            Eigen::Matrix4d e;
            for (int c = 0; c < 4; ++c)
                for (int r = 0; r < 4; ++r)
                    e(r, c) = m[static_cast<std::size_t>(c) * 4 + static_cast<std::size_t>(r)];
            if (!t.is_identity()) trs.SetMatrix(e);
        } else {
            if (t.translation != std::array<double, 3>{0, 0, 0})
                trs.SetTranslation(
                    Eigen::Vector3d(t.translation[0], t.translation[1], t.translation[2]));
            if (t.rotation != std::array<double, 4>{0, 0, 0, 1})
                trs.SetRotation(
                    Eigen::Quaterniond(t.rotation[3], t.rotation[0], t.rotation[1], t.rotation[2]));
            if (t.scale != std::array<double, 3>{1, 1, 1})
                trs.SetScale(Eigen::Vector3d(t.scale[0], t.scale[1], t.scale[2]));
        }
        dn->SetTrsMatrix(trs);
        if (!n.shapes.empty()) {
            const std::uint32_t s0 = n.shapes[0];
            const std::string mesh_name =
                s0 < in.shapes.size() && !in.shapes[s0].name.empty() ? in.shapes[s0].name : n.name;
            MESHPOST_ASSIGN_OR_RETURN(const draco::MeshGroupIndex gi,
                                      group_for(n.shapes, mesh_name));
            if (gi != draco::kInvalidMeshGroupIndex) dn->SetMeshGroupIndex(gi);
        }
    }
    for (std::size_t i = 0; i < in.nodes.size(); ++i)
        for (const std::uint32_t c : in.nodes[i].children) {
            ds.GetNode(draco::SceneNodeIndex(static_cast<std::uint32_t>(i)))
                ->AddChildIndex(draco::SceneNodeIndex(c));
            ds.GetNode(draco::SceneNodeIndex(c))
                ->AddParentIndex(draco::SceneNodeIndex(static_cast<std::uint32_t>(i)));
        }
    for (const std::uint32_t r : in.roots) {
        if (r >= in.nodes.size())
            return make_error(ErrorCode::InvalidMesh,
                              "root node " + num(r) + " of " + num(in.nodes.size()),
                              SourceLocation{main_name});
        ds.AddRootNodeIndex(draco::SceneNodeIndex(r));
    }
    // Shapes no node reaches (e.g. a scene of bare shapes) hang under one extra root
    // (the Scene policy).
    std::vector<std::uint32_t> unplaced;
    for (const std::uint32_t s : unplaced_shapes(in))
        if (mesh_of[s] != kInvalidIndex) unplaced.push_back(s);
    if (!unplaced.empty()) {
        const draco::SceneNodeIndex ni = ds.AddNode();
        ds.GetNode(ni)->SetName(in.nodes.empty() ? in.name : std::string("unplaced"));
        MESHPOST_ASSIGN_OR_RETURN(const draco::MeshGroupIndex gi,
                                  group_for(unplaced, in.shapes[unplaced[0]].name));
        ds.GetNode(ni)->SetMeshGroupIndex(gi);
        ds.AddRootNodeIndex(ni);
        if (!in.nodes.empty())
            diags.push_back({Diagnostic::Kind::Note,
                             "glTF output: " + num(unplaced.size()) +
                                 " shapes no node uses are placed under a root node 'unplaced'",
                             SourceLocation{main_name}});
    }
    if (need_default) {
        draco::Material* dm = ds.GetMaterialLibrary().MutableMaterial(default_material);
        dm->SetName("default");
        dm->SetColorFactor(draco::Vector4f(0.8f, 0.8f, 0.8f, 1.0f));
        dm->SetMetallicFactor(0.0f);
        dm->SetRoughnessFactor(1.0f);
    }
    if (verbatim > 0)
        loss(diags, main_name,
             num(verbatim) + (verbatim == 1 ? " node" : " nodes") +
                 " carried only as source text of another format " +
                 (verbatim == 1 ? "is" : "are") + " not written");
    if (in_source_text > 0)
        loss(diags, main_name,
             num(in_source_text) + (in_source_text == 1 ? " shape" : " shapes") +
                 " inside PROTO text (bodies and instance fields, refined in VRML/X3D output) " +
                 (in_source_text == 1 ? "is" : "are") +
                 " not written: PROTO instances are not expanded");
    return b;
}

// Morph targets (issue #21): GltfEncoder wrote each MorphDelta channel as a custom
// attribute "_TARGET_<t>_<ATTR>" (float VEC3, its data in `bin`); here they move into
// the primitive's targets, POSITION targets with min/max, and each mesh gets the
// default weights its shapes carried (the reader's "meshpost_gltf_morph"). A mesh whose
// primitives do not all have the same targets gets none (the count is returned).
std::size_t write_morph_targets(json& j, std::span<const std::uint8_t> bin, const Scene& scene,
                                const Built& built) {
    std::size_t lost = 0;
    if (!j.contains("meshes") || !j["meshes"].is_array()) return 0;
    for (std::size_t mi = 0; mi < j["meshes"].size(); ++mi) {
        json& m = j["meshes"][mi];
        if (!m.contains("primitives")) continue;
        std::size_t n = 0;
        std::vector<json> targets;
        for (json& p : m["primitives"]) {
            json t = json::array();
            if (p.contains("attributes") && p["attributes"].is_object()) {
                json& attrs = p["attributes"];
                std::vector<std::string> names;
                for (const auto& [name, index] : attrs.items())
                    if (name.starts_with("_TARGET_")) names.push_back(name);
                for (const std::string& name : names) {
                    const std::size_t us = name.find('_', 8);
                    if (us == std::string::npos || us == 8) continue;
                    std::size_t target = 0;
                    for (std::size_t i = 8; i < us; ++i)
                        target = std::isdigit(static_cast<unsigned char>(name[i]))
                                     ? target * 10 + std::size_t(name[i] - '0')
                                     : std::size_t(1) << 20;
                    if (target >= (std::size_t(1) << 16)) continue;
                    const std::string attr = name.substr(us + 1);
                    while (t.size() <= target) t.push_back(json::object());
                    t[target][attr] = attrs[name];
                    attrs.erase(name);
                }
            }
            n = std::max<std::size_t>(n, t.size());
            targets.push_back(std::move(t));
        }
        if (n == 0) continue;
        bool consistent = true;
        for (const json& t : targets) {
            consistent = consistent && t.size() == n;
            for (const json& one : t) consistent = consistent && !one.empty();
        }
        if (!consistent) {
            lost += n;
            continue;  // the accessors stay, unused
        }
        for (std::size_t k = 0; k < targets.size(); ++k) {
            json& p = m["primitives"][k];
            for (json& one : targets[k])
                if (one.contains("POSITION")) {
                    // min/max of a POSITION target (required), from GltfEncoder's data.
                    json& a = j["accessors"][one["POSITION"].get<std::size_t>()];
                    if (!a.contains("bufferView")) continue;
                    const json& bv = j["bufferViews"][a["bufferView"].get<std::size_t>()];
                    const std::uint64_t stride =
                        std::max<std::uint64_t>(bv.value("byteStride", std::uint64_t{0}), 12);
                    const std::uint64_t base = bv.value("byteOffset", std::uint64_t{0}) +
                                               a.value("byteOffset", std::uint64_t{0});
                    const std::uint64_t count = a.value("count", std::uint64_t{0});
                    if (count == 0 || base + (count - 1) * stride + 12 > bin.size()) continue;
                    std::array<float, 3> lo{}, hi{};
                    for (std::uint64_t i = 0; i < count; ++i) {
                        std::array<float, 3> v{};
                        std::memcpy(v.data(), bin.data() + base + i * stride, 12);
                        for (int c = 0; c < 3; ++c) {
                            lo[c] = i == 0 ? v[c] : std::min(lo[c], v[c]);
                            hi[c] = i == 0 ? v[c] : std::max(hi[c], v[c]);
                        }
                    }
                    a["min"] = lo;
                    a["max"] = hi;
                }
            p["targets"] = std::move(targets[k]);
        }
        // Default weights and target names from the shapes of this mesh.
        if (mi < built.group_shapes.size())
            for (const std::uint32_t s : built.group_shapes[mi]) {
                const std::string& e = scene.shapes[s].extras_json;
                if (e.find("meshpost_gltf_morph") == std::string::npos) continue;
                const json ex = json::parse(e, nullptr, false);
                if (!ex.is_object() || !ex.contains("meshpost_gltf_morph")) continue;
                const json& mo = ex["meshpost_gltf_morph"];
                if (mo.contains("weights") && mo["weights"].is_array() && mo["weights"].size() == n)
                    m["weights"] = mo["weights"];
                if (mo.contains("targetNames") && mo["targetNames"].is_array() &&
                    mo["targetNames"].size() == n)
                    m["extras"]["targetNames"] = mo["targetNames"];
                break;
            }
    }
    return lost;
}

// Animation channels of morph weights whose node's mesh has no targets (or another
// count of them) go, and animations left without channels; the count gone is returned.
std::size_t drop_orphan_weight_channels(json& j) {
    if (!j.contains("animations") || !j["animations"].is_array()) return 0;
    std::size_t lost = 0;
    auto targets_of_node = [&](std::uint64_t n) -> std::size_t {
        if (!j.contains("nodes") || n >= j["nodes"].size()) return 0;
        const std::uint64_t mi = j["nodes"][n].value("mesh", ~std::uint64_t{0});
        if (!j.contains("meshes") || mi >= j["meshes"].size()) return 0;
        const json& m = j["meshes"][mi];
        if (!m.contains("primitives") || m["primitives"].empty()) return 0;
        const json& p = m["primitives"][0];
        return p.contains("targets") ? p["targets"].size() : 0;
    };
    json kept = json::array();
    for (json& an : j["animations"]) {
        json channels = json::array();
        for (json& ch : an["channels"]) {
            const bool weights =
                ch.contains("target") && ch["target"].value("path", std::string()) == "weights";
            if (weights && targets_of_node(ch["target"].value("node", ~std::uint64_t{0})) == 0) {
                ++lost;
                continue;
            }
            channels.push_back(std::move(ch));
        }
        if (channels.empty()) continue;
        an["channels"] = std::move(channels);
        kept.push_back(std::move(an));
    }
    j["animations"] = std::move(kept);
    if (j["animations"].empty()) j.erase("animations");
    return lost;
}

// Bytes of a base64 text (the reader's own encoding: no white space, '=' padding).
std::vector<std::uint8_t> from_base64(std::string_view text) {
    std::vector<std::uint8_t> out;
    out.reserve(text.size() / 4 * 3);
    std::uint32_t acc = 0;
    int bits = 0;
    for (const char ch : text) {
        int v = -1;
        if (ch >= 'A' && ch <= 'Z') v = ch - 'A';
        if (ch >= 'a' && ch <= 'z') v = ch - 'a' + 26;
        if (ch >= '0' && ch <= '9') v = ch - '0' + 52;
        if (ch == '+') v = 62;
        if (ch == '/') v = 63;
        if (v < 0) break;
        acc = (acc << 6) | static_cast<std::uint32_t>(v);
        bits += 6;
        if (bits >= 8) {
            bits -= 8;
            out.push_back(static_cast<std::uint8_t>(acc >> bits));
        }
    }
    return out;
}

// Skins and animations of a glTF input (the reader's carry_skins_and_animations, in
// scene.extras_json, node indices already those of the scene): their accessors and
// bufferViews appended to `j` (the views marked "meshpost_carried", offsets from the
// start of the returned bytes, which the caller puts at the end of the BIN), their
// indices renumbered; kept only when the nodes written are the scene's, one to one.
std::vector<std::uint8_t> carry_skins_and_animations(json& j, const Scene& scene,
                                                     const std::string& main_name,
                                                     Diagnostics& diagnostics) {
    if (scene.extras_json.find("meshpost_gltf_carry") == std::string::npos) return {};
    const json all = json::parse(scene.extras_json, nullptr, false);
    if (!all.is_object() || !all.contains("meshpost_gltf_carry")) return {};
    const json& c = all["meshpost_gltf_carry"];
    const std::size_t skins = c.contains("skins") ? c["skins"].size() : 0;
    const std::size_t anims = c.contains("animations") ? c["animations"].size() : 0;
    const bool same_nodes = c.value("nodes", std::size_t{0}) == scene.nodes.size() &&
                            j.contains("nodes") && j["nodes"].size() == scene.nodes.size();
    if (!same_nodes) {
        loss(diagnostics, main_name,
             num(skins) + " skins and " + num(anims) +
                 " animations dropped: the nodes written are not the input's");
        return {};
    }
    for (const char* key : {"bufferViews", "accessors", "skins", "animations"})
        if (!j.contains(key)) j[key] = json::array();
    const std::size_t view0 = j["bufferViews"].size(), acc0 = j["accessors"].size(),
                      skin0 = j["skins"].size();
    for (json v : c["bufferViews"]) {
        v["buffer"] = 0;
        v["meshpost_carried"] = true;
        j["bufferViews"].push_back(std::move(v));
    }
    for (json a : c["accessors"]) {
        if (a.contains("bufferView")) a["bufferView"] = a["bufferView"].get<std::size_t>() + view0;
        j["accessors"].push_back(std::move(a));
    }
    auto acc = [&](json& index) {
        if (index.is_number_unsigned()) index = index.get<std::size_t>() + acc0;
    };
    if (skins > 0)
        for (json s : c["skins"]) {
            if (s.contains("inverseBindMatrices")) acc(s["inverseBindMatrices"]);
            j["skins"].push_back(std::move(s));
        }
    for (const auto& [node, skin] : c["node_skins"].items()) {
        json& n = j["nodes"][std::stoul(node)];
        if (n.contains("mesh")) n["skin"] = skin.get<std::size_t>() + skin0;  // else no mesh left
    }
    if (anims > 0)
        for (json an : c["animations"]) {
            for (json& sm : an["samplers"]) {
                acc(sm["input"]);
                acc(sm["output"]);
            }
            j["animations"].push_back(std::move(an));
        }
    for (const char* key : {"bufferViews", "accessors", "skins", "animations"})
        if (j[key].empty()) j.erase(key);
    return from_base64(c["data"].get<std::string>());
}

void collect_extensions(const json& obj, std::set<std::string>& used) {
    if (!obj.is_object()) return;
    for (const auto& [key, v] : obj.items()) {
        if (key == "extensions" && v.is_object())
            for (const auto& [name, e] : v.items()) used.insert(name);
        if (key != "extras") collect_extensions(v, used);
    }
}

// A file name for an image written beside a .gltf: prefixed_image_name (gltf_uri.h)
// when the input's file name is plain, else "<base>_image<n>.<ext>"; never one of
// `taken`. The output's stem comes first, as in "<base>.bin", so that outputs
// written into one folder (a batch, or two models' DuckCM.png) never replace each
// other's images.
std::string image_file_name(const Texture& t, std::size_t n, const std::string& base,
                            std::set<std::string>& taken) {
    std::string name = prefixed_image_name(t.uri, base);
    const bool plain = !name.empty();
    if (!plain || taken.count(name)) {
        const std::string ext = t.mime_type == "image/jpeg"                         ? ".jpg"
                                : t.mime_type == "image/png" || t.mime_type.empty() ? ".png"
                                : t.mime_type == "image/webp"                       ? ".webp"
                                                                                    : ".bin";
        for (std::size_t k = n;; ++k) {
            name = base + "_image" + num(k) + ext;
            if (!taken.count(name)) break;
        }
    }
    taken.insert(name);
    return name;
}

// Material texture slots, textures, samplers and images (issue #21). Draco's encoder
// got the materials without textures (build_materials). A material read from glTF
// (the reader's "meshpost_gltf_material") is written as it was, every texture slot
// (base colour, normal, occlusion, emissive, metallicRoughness, KHR_materials_*) with
// its texCoord, scale/strength, KHR_texture_transform, texture and sampler; other
// materials get their base colour texture, wrap modes and UV transform. GLB images
// go into the BIN after everything else (their bufferViews are marked
// "meshpost_carried", offsets from the start of `carried`); a .gltf's images become
// files beside it (`image_files`, named by image_file_name).
void write_material_textures(json& j, const Scene& scene, bool embed, const std::string& base,
                             std::set<std::string> taken, std::vector<std::uint8_t>& carried,
                             std::vector<EncodedFile>& image_files, const std::string& main_name,
                             Diagnostics& diagnostics) {
    json textures = json::array(), samplers = json::array(), images = json::array();
    std::map<std::string, std::size_t> texture_of, sampler_of;
    std::map<std::size_t, std::optional<std::size_t>> image_of;  // Scene texture -> image
    std::set<std::string> used;
    std::set<std::string> lost;
    auto image = [&](const json& source) -> std::optional<std::size_t> {
        if (!source.is_number_unsigned() || source.get<std::uint64_t>() >= scene.textures.size())
            return std::nullopt;
        const std::size_t t = source.get<std::size_t>();
        if (const auto it = image_of.find(t); it != image_of.end()) return it->second;
        const Texture& tex = scene.textures[t];
        if (tex.data.empty()) {
            lost.insert("texture " + num(t) + " ('" + (tex.uri.empty() ? tex.name : tex.uri) +
                        "') has no image bytes");
            return image_of[t] = std::nullopt;
        }
        const std::string mime = tex.mime_type.empty() ? std::string("image/png") : tex.mime_type;
        json im = json::object();
        if (!tex.name.empty() && tex.name != tex.uri) im["name"] = tex.name;
        if (embed) {
            while (carried.size() % 4 != 0) carried.push_back(0);
            if (!j.contains("bufferViews")) j["bufferViews"] = json::array();
            im["bufferView"] = j["bufferViews"].size();
            j["bufferViews"].push_back({{"buffer", 0},
                                        {"byteOffset", carried.size()},
                                        {"byteLength", tex.data.size()},
                                        {"meshpost_carried", true}});
            carried.insert(carried.end(), tex.data.begin(), tex.data.end());
            im["mimeType"] = mime;
        } else {
            const std::string file = image_file_name(tex, images.size(), base, taken);
            im["uri"] = file;
            image_files.push_back({file, tex.data});
        }
        images.push_back(std::move(im));
        return image_of[t] = images.size() - 1;
    };
    auto sampler = [&](const json& s) -> std::size_t {
        const std::string key = s.dump();
        if (const auto it = sampler_of.find(key); it != sampler_of.end()) return it->second;
        samplers.push_back(s);
        return sampler_of[key] = samplers.size() - 1;
    };
    // A texture: `entry` is {"texture": ..., "sampler": ...} with Scene texture sources.
    auto texture = [&](const std::string& key, const json& entry) -> std::optional<std::size_t> {
        if (const auto it = texture_of.find(key); it != texture_of.end()) return it->second;
        json tex = entry.contains("texture") ? entry["texture"] : json::object();
        if (!tex.is_object()) return std::nullopt;
        bool ok = true;
        auto map = [&](json& holder) {
            if (!holder.is_object() || !holder.contains("source")) return;
            const auto im = image(holder["source"]);
            if (im) holder["source"] = *im;
            ok = ok && im.has_value();
        };
        map(tex);
        if (tex.contains("extensions") && tex["extensions"].is_object())
            for (auto& [name, ext] : tex["extensions"].items()) map(ext);
        if (!ok) return std::nullopt;
        if (entry.contains("sampler") && entry["sampler"].is_object())
            tex["sampler"] = sampler(entry["sampler"]);
        textures.push_back(std::move(tex));
        return texture_of[key] = textures.size() - 1;
    };
    const bool have_materials = j.contains("materials") && j["materials"].is_array();
    for (std::size_t i = 0; i < scene.materials.size(); ++i) {
        const Material& m = scene.materials[i];
        if (!have_materials || j["materials"].size() <= i) break;
        json carried_material;
        if (m.extras_json.find("meshpost_gltf_material") != std::string::npos) {
            const json ex = json::parse(m.extras_json, nullptr, false);
            if (ex.is_object() && ex.contains("meshpost_gltf_material") &&
                ex["meshpost_gltf_material"].is_object())
                carried_material = ex["meshpost_gltf_material"];
        }
        if (carried_material.contains("material") && carried_material["material"].is_object() &&
            carried_material["material"].value("name", std::string()) == m.name) {
            json mat = carried_material["material"];
            const json& entries =
                carried_material.contains("textures") && carried_material["textures"].is_object()
                    ? carried_material["textures"]
                    : json::object();
            gltf::for_each_texture_slot(mat, [&](json& slot, const std::string& path) {
                const std::string index = slot["index"].dump();
                std::optional<std::size_t> t;
                if (entries.contains(index))
                    t = texture(main_name + "#" + index + entries[index].dump(), entries[index]);
                if (!t) {
                    lost.insert("material '" + m.name + "' " + path);
                    return false;
                }
                slot["index"] = *t;
                return true;
            });
            collect_extensions(mat, used);
            j["materials"][i] = std::move(mat);
            continue;
        }
        if (m.base_color_texture < 0) continue;
        // Not from glTF (or not matched): the base colour texture of the Material.
        const auto t = static_cast<std::size_t>(m.base_color_texture);
        json s = json::object();
        if (t < scene.textures.size()) {
            if (!scene.textures[t].repeat_s) s["wrapS"] = 33071;
            if (!scene.textures[t].repeat_t) s["wrapT"] = 33071;
        }
        if (m.extras_json.find("meshpost_base_color_filters") != std::string::npos) {
            const json ex = json::parse(m.extras_json, nullptr, false);
            const auto f = ex.is_object() ? ex.find("meshpost_base_color_filters") : ex.end();
            if (f != ex.end() && f->is_array() && f->size() == 2) {
                // Draco's TextureMap filter numbering: NEAREST, LINEAR, then the mipmaps.
                static const int kGl[] = {9728, 9729, 9984, 9985, 9986, 9987};
                auto gl = [&](const json& v) {
                    const int k = v.is_number_integer() ? v.get<int>() - 1 : -1;
                    return k >= 0 && k < 6 ? kGl[k] : 0;
                };
                if (gl((*f)[0]) != 0) s["minFilter"] = gl((*f)[0]);
                if (gl((*f)[1]) != 0 && gl((*f)[1]) < 9984) s["magFilter"] = gl((*f)[1]);
            }
        }
        json entry = {{"texture", {{"source", t}}}};
        if (!s.empty()) entry["sampler"] = s;
        const auto ti = texture("scene#" + num(t) + entry.dump(), entry);
        if (!ti) {
            lost.insert("material '" + m.name + "' base colour texture");
            continue;
        }
        json slot = {{"index", *ti}};
        if (m.base_color_texcoord != 0) slot["texCoord"] = m.base_color_texcoord;
        if (m.texture_transform) {
            // Column-major T * R * S of KHR_texture_transform (see uv_matrix in
            // gltf_reader.cpp), R = mat3(cos, sin, 0, -sin, cos, 0, 0, 0, 1); a shear
            // cannot be expressed.
            const auto& x = *m.texture_transform;
            const double sx = std::hypot(x[0], x[1]), sy = std::hypot(x[3], x[4]);
            const double shear = sx > 0 && sy > 0 ? (x[0] * x[3] + x[1] * x[4]) / (sx * sy) : 1.0;
            if (sx == 0 || sy == 0 || std::abs(shear) > 1e-6) {
                lost.insert("material '" + m.name + "' texture transform (a shear)");
            } else {
                slot["extensions"]["KHR_texture_transform"] = {
                    {"offset", {x[6], x[7]}},
                    {"rotation", std::atan2(x[1] / sx, x[0] / sx)},
                    {"scale", {sx, sy}}};
                used.insert("KHR_texture_transform");
            }
        }
        j["materials"][i]["pbrMetallicRoughness"]["baseColorTexture"] = std::move(slot);
    }
    if (!textures.empty()) j["textures"] = std::move(textures);
    if (!samplers.empty()) j["samplers"] = std::move(samplers);
    if (!images.empty()) j["images"] = std::move(images);
    if (!used.empty()) {
        if (!j.contains("extensionsUsed")) j["extensionsUsed"] = json::array();
        for (const std::string& e : used)
            if (std::find(j["extensionsUsed"].begin(), j["extensionsUsed"].end(), e) ==
                j["extensionsUsed"].end())
                j["extensionsUsed"].push_back(e);
    }
    if (!lost.empty()) {
        std::string names;
        for (const auto& n : lost) names += (names.empty() ? "" : "; ") + n;
        loss(diagnostics, main_name, "material textures not written: " + names);
    }
}

// The geometry node type of a Shape meshpost keeps only as source text ("Box",
// "Text", ...; "" when the text does not say): VRML/X3D classic `geometry [DEF n] T`,
// or X3D XML's first child element of <Shape> other than Appearance and metadata.
std::string verbatim_geometry(const Verbatim& v) {
    const std::string& t = v.text;
    auto word_at = [&t](std::size_t p) {
        const std::size_t end = t.find_first_of(" \t\r\n{}[]#\"',/>", p);
        return t.substr(p, (end == std::string::npos ? t.size() : end) - p);
    };
    if (v.syntax == Format::X3d) {
        int depth = 0;
        for (std::size_t p = t.find('<'); p != std::string::npos; p = t.find('<', p + 1)) {
            if (t.compare(p, 4, "<!--") == 0 || t.compare(p, 2, "<?") == 0) continue;
            if (t.compare(p, 2, "</") == 0) {
                --depth;
                continue;
            }
            const std::string name = word_at(p + 1);
            const std::size_t close = t.find('>', p);
            const bool self_closing =
                close != std::string::npos && close > 0 && t[close - 1] == '/';
            if (depth == 1 && name != "Appearance" && name.rfind("Metadata", 0) != 0 &&
                name != "IS")
                return name;
            if (!self_closing) ++depth;
        }
        return "";
    }
    const auto skip = [&t](std::size_t p) {
        while (p < t.size()) {
            if (t[p] == '#') {
                p = t.find('\n', p);
                if (p == std::string::npos) return t.size();
            } else if (std::isspace(static_cast<unsigned char>(t[p])) == 0 && t[p] != ',') {
                return p;
            }
            ++p;
        }
        return p;
    };
    for (std::size_t p = t.find("geometry"); p != std::string::npos;
         p = t.find("geometry", p + 8)) {
        const bool alone_before =
            p == 0 || std::isspace(static_cast<unsigned char>(t[p - 1])) != 0 || t[p - 1] == '{';
        std::size_t q = skip(p + 8);
        if (!alone_before || q == p + 8) continue;
        std::string name = word_at(q);
        if (name == "DEF") {
            q = skip(q + 3);
            q = skip(q + word_at(q).size());
            name = word_at(q);
        }
        return name == "USE" ? std::string() : name;
    }
    return "";
}

// No mesh to write although the scene had surfaces: Shapes of geometry meshpost
// keeps only as source text (Box, Sphere, Text, ElevationGrid, ...) or shapes inside
// PROTO text. A glTF without them is no output, so an error that says what the scene
// had, by geometry type, as the single-mesh writers do ("nothing to write as ...").
// A scene of lines and points only, of empty shapes, or of nothing at all still
// writes its (empty, valid) glTF with exit 0: ROBUSTNESS T12 and V19.
std::optional<Error> nothing_to_write(const Scene& in, Format format,
                                      const std::string& main_name) {
    const std::string what = format == Format::Glb ? "GLB" : "glTF";
    std::map<std::string, std::size_t> text_shapes;
    std::size_t text_total = 0, surfaces = 0;
    for (const Node& n : in.nodes)
        if (n.verbatim && type_name(n) == "Shape") {
            ++text_total;
            const std::string type = verbatim_geometry(*n.verbatim);
            ++text_shapes[type];
            surfaces += !type.empty() && type != "PointSet" && type != "IndexedLineSet" &&
                        type != "LineSet" && type != "Polyline2D" && type != "Polypoint2D";
        }
    std::vector<std::string> had;
    if (text_total > 0) {
        std::string kinds;
        for (const auto& [type, count] : text_shapes) {
            kinds += kinds.empty() ? "" : ", ";
            if (type.empty())
                kinds += num(count) + (count == 1 ? " Shape" : " Shapes") + " of other geometry";
            else
                kinds += num(count) + " " + type + (count == 1 ? " node" : " nodes");
        }
        had.push_back(kinds + (text_total == 1 ? ", a geometry" : ", geometry") +
                      " meshpost does not read and keeps only as source text (written again "
                      "by VRML/X3D output), not written to " +
                      what);
    }
    const std::vector<bool> source_text = shapes_in_source_text(in);
    const auto proto =
        static_cast<std::size_t>(std::count(source_text.begin(), source_text.end(), true));
    if (proto > 0)
        had.push_back(num(proto) + (proto == 1 ? " shape" : " shapes") +
                      " inside PROTO text (PROTO instances are not expanded)");
    std::size_t empty = 0;
    for (std::size_t i = 0; i < in.shapes.size(); ++i)
        empty += !source_text[i] && in.shapes[i].mesh.vertex_count() == 0;
    if (empty > 0)
        had.push_back(num(empty) + (empty == 1 ? " empty shape" : " empty shapes") +
                      " (no vertices)");
    if (surfaces + proto == 0) return std::nullopt;
    std::string m = "nothing to write as " + what + ": no meshes; the scene has ";
    for (std::size_t i = 0; i < had.size(); ++i)
        m += (i == 0 ? "" : i + 1 == had.size() ? " and " : ", ") + had[i];
    return Error{ErrorCode::Unsupported, m, SourceLocation{main_name}};
}

Result<std::vector<EncodedFile>> encode_gltf(const Scene& scene, Format format,
                                             const WriteOptions& options,
                                             const std::string& main_name,
                                             Diagnostics& diagnostics) {
    if (options.draco) MESHPOST_TRY(check_draco_options(options));
    if (options.draco && options.draco_position_bits == 0)
        return make_error(ErrorCode::Usage,
                          "KHR_draco_mesh_compression needs position quantization bits 1..30",
                          SourceLocation{main_name});
    MESHPOST_ASSIGN_OR_RETURN(Built built, build_scene(scene, options, main_name, diagnostics));
    if (built.scene.NumMeshes() == 0)
        if (auto nothing = nothing_to_write(scene, format, main_name)) return std::move(*nothing);
    draco::GltfEncoder encoder;
    draco::EncoderBuffer buffer;
    const draco::Status st = encoder.EncodeToBuffer(built.scene, &buffer);
    if (!st.ok())
        return make_error(ErrorCode::Internal,
                          "Draco glTF encoder failed: " + st.error_msg_string(),
                          SourceLocation{main_name});
    const std::span<const std::uint8_t> glb(reinterpret_cast<const std::uint8_t*>(buffer.data()),
                                            buffer.size());
    const ReadContext ctx{main_name, {}, nullptr, nullptr};
    MESHPOST_ASSIGN_OR_RETURN(const GlbParts parts, parse_glb(glb, ctx));
    json j = json::parse(parts.json);
    MESHPOST_ASSIGN_OR_RETURN(DirectBin bin,
                              fill_placeholders(j, parts.bin, built.direct, main_name));
    // Skins and animations, then (GLB) images: their bytes go after everything else
    // in the BIN. A .gltf's images are files beside it.
    const std::size_t morph_lost = write_morph_targets(j, parts.bin, scene, built);
    if (morph_lost > 0)
        loss(diagnostics, main_name,
             num(morph_lost) +
                 " morph targets dropped: the primitives of their mesh do not all have them");
    std::vector<std::uint8_t> carried =
        carry_skins_and_animations(j, scene, main_name, diagnostics);
    if (const std::size_t gone = drop_orphan_weight_channels(j); gone > 0)
        loss(diagnostics, main_name,
             num(gone) + " animation channels of morph weights dropped with their targets");
    const std::string stem = std::filesystem::path(main_name).stem().string();
    const std::string base = stem.empty() || stem == "-" ? std::string("scene") : stem;
    const std::string bin_name = base + ".bin";
    std::vector<EncodedFile> image_files;
    write_material_textures(j, scene, format == Format::Glb, base, {main_name, bin_name}, carried,
                            image_files, main_name, diagnostics);
    const std::uint64_t carried_at = (bin.size + 3) / 4 * 4;
    if (!carried.empty()) {
        bin.size = carried_at + carried.size();
        if (!j.contains("buffers") || j["buffers"].empty())
            j["buffers"] = json::array({json::object()});
        j["buffers"][0]["byteLength"] = bin.size;
        for (json& v : j["bufferViews"])
            if (v.value("meshpost_carried", false)) {
                v.erase("meshpost_carried");
                v["byteOffset"] = v["byteOffset"].get<std::uint64_t>() + carried_at;
            }
    }
    auto write_carried = [&](std::uint8_t* dst) {
        if (!carried.empty()) std::memcpy(dst + carried_at, carried.data(), carried.size());
    };
    const bool has_bin = parts.has_bin || bin.size > 0;
    j["asset"]["generator"] = options.generator;
    j["asset"]["version"] = "2.0";
    if (!scene.header_comment.empty()) j["asset"]["copyright"] = scene.header_comment;
    if (!scene.name.empty() && j.contains("scenes") && j["scenes"].is_array() &&
        !j["scenes"].empty())
        j["scenes"][0]["name"] = scene.name;
    // Mesh names (Draco keeps them on the mesh group only).
    if (j.contains("meshes") && j["meshes"].size() == built.group_names.size())
        for (std::size_t i = 0; i < built.group_names.size(); ++i)
            if (!built.group_names[i].empty()) j["meshes"][i]["name"] = built.group_names[i];
    // "extras" of nodes and materials, matched by index and name (extensions are
    // not carried: they may reference objects that are not written).
    auto carry_extras = [&](const char* key, std::size_t count, auto&& name_of, auto&& extras_of) {
        if (!j.contains(key) || !j[key].is_array() || j[key].size() < count) return;
        for (std::size_t i = 0; i < count; ++i) {
            const std::string& e = extras_of(i);
            if (e.empty() || j[key][i].value("name", std::string()) != name_of(i)) continue;
            const json src = json::parse(e, nullptr, false);
            if (src.is_object() && src.contains("extras")) j[key][i]["extras"] = src["extras"];
        }
    };
    carry_extras(
        "nodes", scene.nodes.size(),
        [&](std::size_t i) -> const std::string& { return scene.nodes[i].name; },
        [&](std::size_t i) -> const std::string& { return scene.nodes[i].extras_json; });
    // Cameras (from a glTF input, in their node's extras_json), on the node written
    // at the same index with the same name.
    std::size_t cameras_lost = 0;
    for (std::size_t i = 0; i < scene.nodes.size(); ++i) {
        const std::string& e = scene.nodes[i].extras_json;
        if (e.find("\"camera\"") == std::string::npos) continue;
        const json src = json::parse(e, nullptr, false);
        if (!src.is_object() || !src.contains("camera") || !src["camera"].is_object()) continue;
        if (!j.contains("nodes") || j["nodes"].size() <= i ||
            j["nodes"][i].value("name", std::string()) != scene.nodes[i].name) {
            ++cameras_lost;
            continue;
        }
        if (!j.contains("cameras")) j["cameras"] = json::array();
        json& cams = j["cameras"];
        const auto same = std::find(cams.begin(), cams.end(), src["camera"]);
        j["nodes"][i]["camera"] = static_cast<std::size_t>(same - cams.begin());
        if (same == cams.end()) cams.push_back(src["camera"]);
    }
    if (cameras_lost > 0)
        loss(diagnostics, main_name,
             num(cameras_lost) + " cameras dropped: their nodes were written elsewhere");
    carry_extras(
        "materials", scene.materials.size(),
        [&](std::size_t i) -> const std::string& { return scene.materials[i].name; },
        [&](std::size_t i) -> const std::string& { return scene.materials[i].extras_json; });
    // bufferView targets: vertex attributes 34962, indices 34963 (not for images or Draco
    // data).
    if (j.contains("meshes") && j.contains("accessors") && j.contains("bufferViews")) {
        auto target = [&](const json& acc_index, int value) {
            if (!acc_index.is_number_unsigned()) return;
            const auto& acc = j["accessors"][acc_index.get<std::size_t>()];
            if (!acc.contains("bufferView")) return;
            auto& bv = j["bufferViews"][acc["bufferView"].get<std::size_t>()];
            if (!bv.contains("target")) bv["target"] = value;
        };
        for (const auto& m : j["meshes"])
            for (const auto& p : m["primitives"]) {
                if (p.contains("extensions") &&
                    p["extensions"].contains("KHR_draco_mesh_compression"))
                    continue;
                if (p.contains("indices")) target(p["indices"], 34963);
                if (p.contains("attributes"))
                    for (const auto& [name, a] : p["attributes"].items()) target(a, 34962);
            }
    }
    // glTF arrays, when present, must not be empty (validator EMPTY_ENTITY): an
    // empty scene gets no "meshes": [] or "accessors": [] (fuzz finding).
    auto drop_empty_arrays = [](json& object) {
        for (auto it = object.begin(); it != object.end();)
            it = it->is_array() && it->empty() ? object.erase(it) : std::next(it);
    };
    drop_empty_arrays(j);
    for (const char* key : {"scenes", "nodes"})
        if (j.contains(key) && j[key].is_array())
            for (json& e : j[key])
                if (e.is_object()) drop_empty_arrays(e);
    // glTF JSON is UTF-8; names and strings from old VRML files may be Latin-1
    // (V5). Invalid sequences become U+FFFD, and the loss is reported.
    auto dump = [&](int indent) {
        try {
            return j.dump(indent, ' ');
        } catch (const json::type_error&) {
            return j.dump(indent, ' ', false, json::error_handler_t::replace);
        }
    };
    bool bad_utf8 = false;
    try {
        (void)j.dump();
    } catch (const json::type_error&) {
        bad_utf8 = true;
    }
    if (bad_utf8)
        diagnostics.push_back(Diagnostic{Diagnostic::Kind::Loss,
                                         "glTF output: names or strings that are not valid "
                                         "UTF-8 have their bad bytes replaced by U+FFFD",
                                         {main_name}});
    const std::string text = dump(-1);
    std::vector<EncodedFile> files;
    if (format == Format::Glb) {
        const std::uint64_t total = 28 + text.size() + bin.size + 6;
        if (total > 0xffffffffull)
            return make_error(ErrorCode::LimitExceeded,
                              "GLB output would be over 4 GiB (its length field is 32-bit)",
                              SourceLocation{main_name});
        std::size_t at = 0;
        files.push_back({"", glb_frame(text, bin.size, has_bin, &at)});
        write_direct_bin(bin, parts.bin, built.direct, files.back().bytes.data() + at);
        write_carried(files.back().bytes.data() + at);
    } else {
        if (has_bin && j.contains("buffers") && j["buffers"].is_array() && !j["buffers"].empty()) {
            j["buffers"][0]["uri"] = bin_name;
            files.push_back({bin_name, std::vector<std::uint8_t>(bin.size)});
            write_direct_bin(bin, parts.bin, built.direct, files.back().bytes.data());
            write_carried(files.back().bytes.data());
        }
        const std::string out = dump(1);
        files.insert(files.begin(),
                     EncodedFile{"", std::vector<std::uint8_t>(out.begin(), out.end())});
        for (EncodedFile& f : image_files) files.push_back(std::move(f));
    }
    return files;
}

}  // namespace

std::string prefixed_image_name(const std::string& uri, const std::string& base) {
    const std::string name = std::filesystem::path(uri).filename().string();
    const bool plain =
        !name.empty() && name.front() != '.' && std::all_of(name.begin(), name.end(), [](char c) {
            return std::isalnum(static_cast<unsigned char>(c)) || c == '.' || c == '_' || c == '-';
        });
    if (!plain) return {};
    return name.starts_with(base + "_") ? name : base + "_" + name;
}

Result<std::vector<EncodedFile>> write_gltf(const Scene& scene, Format format,
                                            const WriteOptions& options,
                                            const std::string& main_name,
                                            Diagnostics& diagnostics) {
    return guard_exceptions(
        {.out_of_memory = "out of memory while encoding glTF", .threw = "glTF writer failed: "},
        SourceLocation{main_name},
        [&] { return encode_gltf(scene, format, options, main_name, diagnostics); });
}

}  // namespace meshpost::detail
