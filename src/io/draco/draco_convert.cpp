// SPDX-License-Identifier: Apache-2.0
// draco::Mesh <-> meshpost::Mesh. See draco_convert.h for the model.
#include "io/draco/draco_convert.h"

#include <draco/attributes/attribute_quantization_transform.h>
#include <draco/attributes/point_attribute.h>
#include <draco/mesh/mesh.h>
#include <draco/metadata/geometry_metadata.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cstring>
#include <span>
#include <string>
#include <vector>

#include "core/channel.h"

namespace meshpost::detail {
namespace {

using draco::AttributeValueIndex;
using draco::GeometryAttribute;
using draco::PointIndex;

std::string num(std::uint64_t v) { return std::to_string(v); }

struct Semantic {
    AttributeKind kind;
    std::string name;
};

// glTF-style names: NORMAL, TEXCOORD_n, COLOR_n, ...; GENERIC keeps its "name"
// metadata when Draco has one.
Semantic semantic_of(const draco::Mesh& in, int att_id, std::array<int, 16>& seen) {
    const draco::PointAttribute* att = in.attribute(att_id);
    const int type = att->attribute_type();
    const int n = (type >= 0 && type < 16) ? seen[static_cast<std::size_t>(type)]++ : 0;
    auto indexed = [n](const char* base) { return std::string(base) + "_" + std::to_string(n); };
    switch (att->attribute_type()) {
        case GeometryAttribute::NORMAL:
            return {AttributeKind::Normal, n == 0 ? std::string("NORMAL") : indexed("NORMAL")};
        case GeometryAttribute::TEX_COORD:
            return {AttributeKind::TexCoord, indexed("TEXCOORD")};
        case GeometryAttribute::COLOR:
            return {AttributeKind::Color, indexed("COLOR")};
        case GeometryAttribute::TANGENT:
            return {AttributeKind::Tangent, n == 0 ? std::string("TANGENT") : indexed("TANGENT")};
        case GeometryAttribute::JOINTS:
            return {AttributeKind::Joints, indexed("JOINTS")};
        case GeometryAttribute::WEIGHTS:
            return {AttributeKind::Weights, indexed("WEIGHTS")};
        case GeometryAttribute::MATERIAL:
            return {AttributeKind::Generic,
                    n == 0 ? std::string("_MATERIAL") : indexed("_MATERIAL")};
        default:
            break;
    }
    std::string name;
    if (const draco::AttributeMetadata* md = in.GetAttributeMetadataByAttributeId(att_id)) {
        if (!md->GetEntryString("name", &name)) name.clear();
    }
    if (name.empty()) name = indexed("_GENERIC");
    // Types the Draco bitstream stores as GENERIC, named by our .drc writer.
    if (name == "TANGENT" || name.starts_with("TANGENT_")) return {AttributeKind::Tangent, name};
    if (name.starts_with("JOINTS_")) return {AttributeKind::Joints, name};
    if (name.starts_with("WEIGHTS_")) return {AttributeKind::Weights, name};
    // Integer ids (EXT_mesh_features), as the glTF writer names them.
    if (name.starts_with("_FEATURE_ID_")) return {AttributeKind::Id, name};
    // glTF morph target deltas (AttributeKind::MorphDelta), as the glTF reader names them.
    if (name.starts_with("TARGET_")) return {AttributeKind::MorphDelta, name};
    return {AttributeKind::Generic, name};
}

Result<std::vector<float>> read_values(const draco::PointAttribute& att, int components,
                                       const std::string& label, const ReadContext& ctx) {
    std::vector<float> values(att.size() * static_cast<std::size_t>(components));
    const std::size_t row = sizeof(float) * static_cast<std::size_t>(components);
    if (att.data_type() == draco::DT_FLOAT32 && att.num_components() == components &&
        att.byte_stride() == static_cast<std::int64_t>(row) && att.buffer() != nullptr &&
        att.buffer()->data_size() >= att.byte_offset() + att.size() * row) {
        // What ConvertValue does for float to float, one copy for all values.
        if (!values.empty())
            std::memcpy(values.data(), att.buffer()->data() + att.byte_offset(),
                        values.size() * sizeof(float));
        return values;
    }
    for (std::size_t i = 0; i < att.size(); ++i) {
        const auto avi = AttributeValueIndex(static_cast<std::uint32_t>(i));
        if (!att.ConvertValue<float>(avi, static_cast<std::int8_t>(components),
                                     values.data() + i * static_cast<std::size_t>(components)))
            return make_error(ErrorCode::Parse,
                              label + " value " + num(i) + " cannot be converted to float",
                              ctx.at());
    }
    return values;
}

// Numbers `count` values of `comps` floats each (1 to 4) by bit-identical equality,
// in order of first occurrence: canon[i] is the number of value i's first copy.
// Returns how many distinct values there are. An open-addressing table of
// first-copy indices (std::unordered_map took 0.25 s on a 1.1M-face glTF).
std::uint32_t number_equal_values(const float* values, std::size_t count, int comps,
                                  std::vector<std::uint32_t>& canon) {
    canon.resize(count);
    auto word = [&](std::size_t i, int c) {
        return std::bit_cast<std::uint32_t>(values[i * static_cast<std::size_t>(comps) + c]);
    };
    auto hash = [&](std::size_t i) {
        std::uint64_t h = 0x9e3779b97f4a7c15ull;
        for (int c = 0; c < comps; ++c) h = (h ^ word(i, c)) * 0xff51afd7ed558ccdull;
        return h ^ (h >> 32);
    };
    std::size_t capacity = 16;
    while (capacity < 2 * count) capacity *= 2;
    constexpr std::uint32_t kEmpty = 0xffffffffu;
    std::vector<std::uint32_t> first(capacity, kEmpty);  // slot -> index of a first copy
    std::uint32_t distinct = 0;
    for (std::size_t i = 0; i < count; ++i) {
        std::size_t slot = static_cast<std::size_t>(hash(i)) & (capacity - 1);
        for (;; slot = (slot + 1) & (capacity - 1)) {
            const std::uint32_t f = first[slot];
            if (f == kEmpty) {
                first[slot] = static_cast<std::uint32_t>(i);
                canon[i] = distinct++;
                break;
            }
            bool equal = true;
            for (int c = 0; c < comps && equal; ++c) equal = word(f, c) == word(i, c);
            if (equal) {
                canon[i] = canon[f];
                break;
            }
        }
    }
    return distinct;
}

// The distinct values of number_equal_values, in their numbering order.
std::vector<float> first_copies(const float* values, std::size_t count, int comps,
                                const std::vector<std::uint32_t>& canon, std::uint32_t distinct) {
    const auto row = static_cast<std::size_t>(comps);
    std::vector<float> unique(std::size_t{distinct} * row);
    std::uint32_t filled = 0;
    for (std::size_t i = 0; i < count && filled < distinct; ++i)
        if (canon[i] == filled) {  // first copies come in order
            std::memcpy(unique.data() + std::size_t{filled} * row, values + i * row,
                        sizeof(float) * row);
            ++filled;
        }
    return unique;
}

}  // namespace

Result<Quantization> dequantize_positions(draco::Mesh& mesh, const ReadContext& ctx) {
    draco::PointAttribute* pos =
        mesh.attribute(mesh.GetNamedAttributeId(GeometryAttribute::POSITION));
    if (pos == nullptr) return Quantization{};
    const draco::AttributeTransformData* td = pos->GetAttributeTransformData();
    if (td == nullptr || td->transform_type() != draco::ATTRIBUTE_QUANTIZATION_TRANSFORM)
        return Quantization{};
    draco::AttributeQuantizationTransform transform;
    if (!transform.InitFromAttribute(*pos) || pos->num_components() < 1 ||
        pos->num_components() > 3 || transform.range() <= 0 ||
        static_cast<int>(transform.min_values().size()) < pos->num_components())
        return make_error(ErrorCode::Parse, "Draco POSITION quantization parameters are invalid",
                          ctx.at());
    draco::PointAttribute values;
    values.Init(GeometryAttribute::POSITION, pos->num_components(), draco::DT_FLOAT32, false,
                pos->size());
    if (!pos->is_mapping_identity()) {
        values.SetExplicitMapping(mesh.num_points());
        for (draco::PointIndex p(0); p < mesh.num_points(); ++p)
            values.SetPointMapEntry(p, pos->mapped_index(p));
    }
    if (!transform.InverseTransformAttribute(*pos, &values))
        return make_error(ErrorCode::Parse, "Draco POSITION values cannot be dequantized",
                          ctx.at());
    values.set_unique_id(pos->unique_id());
    pos->CopyFrom(values);
    Quantization q;
    q.bits = static_cast<std::uint8_t>(transform.quantization_bits());
    q.range = transform.range();
    // Draco's Dequantizer steps by range / max_quantized_value, in float.
    q.step = static_cast<double>(transform.range() /
                                 static_cast<float>((1u << transform.quantization_bits()) - 1));
    for (int c = 0; c < pos->num_components(); ++c) q.origin[c] = transform.min_value(c);
    q.has_grid = true;
    return q;
}

std::size_t count_unreferenced_vertices(const Mesh& mesh) {
    std::vector<bool> used(mesh.positions.size(), false);
    for (const std::uint32_t i : mesh.indices)
        if (i < used.size()) used[i] = true;
    std::size_t n = 0;
    for (const bool u : used) n += u ? 0 : 1;
    return n;
}

Result<Mesh> mesh_from_draco(const draco::Mesh& in, const ReadContext& ctx,
                             const FromDracoOptions& options) {
    const draco::PointAttribute* pos = in.GetNamedAttribute(GeometryAttribute::POSITION);
    if (pos == nullptr)
        return make_error(ErrorCode::Parse, options.what + " mesh has no POSITION attribute",
                          ctx.at());
    const std::uint64_t num_points = in.num_points();
    const std::uint64_t num_faces = in.num_faces();
    if (ctx.options != nullptr) {
        const Limits& lim = ctx.options->limits;
        // Welding counts vertices after merging equal positions (Draco's glTF decoder
        // merges them before), so only a bound on the memory is checked here then.
        const std::uint64_t slack = options.weld_duplicate_positions ? 4 : 1;
        if (pos->size() > slack * lim.max_vertices || num_points > 4 * lim.max_vertices)
            return make_error(ErrorCode::LimitExceeded,
                              options.what + " mesh has " + num(pos->size()) + " positions, over " +
                                  "the limit of " + num(lim.max_vertices) +
                                  " (raise it with --max-vertices)",
                              ctx.at());
        if (num_faces > lim.max_faces)
            return make_error(ErrorCode::LimitExceeded,
                              options.what + " mesh has " + num(num_faces) + " faces, over the " +
                                  "limit of " + num(lim.max_faces) + " (raise it with --max-faces)",
                              ctx.at());
    }
    if (pos->num_components() < 2 || pos->num_components() > 4)
        return make_error(ErrorCode::Parse,
                          options.what + " POSITION has " + num(pos->num_components()) +
                              " components (expected 3)",
                          ctx.at());
    MESHPOST_ASSIGN_OR_RETURN(const std::vector<float> pos_values,
                              read_values(*pos, 3, options.what + " POSITION", ctx));

    Mesh out;
    const std::size_t num_values = pos->size();
    // vertex_of_value: position value index -> meshpost vertex.
    std::vector<std::uint32_t> vertex_of_value(num_values);
    if (options.weld_duplicate_positions) {
        const std::uint32_t distinct =
            number_equal_values(pos_values.data(), num_values, 3, vertex_of_value);
        const std::vector<float> unique =
            first_copies(pos_values.data(), num_values, 3, vertex_of_value, distinct);
        out.positions.resize(distinct);
        for (std::size_t v = 0; v < distinct; ++v)
            out.positions[v] = {unique[3 * v], unique[3 * v + 1], unique[3 * v + 2]};
        if (ctx.options != nullptr && out.positions.size() > ctx.options->limits.max_vertices)
            return make_error(ErrorCode::LimitExceeded,
                              options.what + " mesh has " + num(out.positions.size()) +
                                  " vertices, over the limit of " +
                                  num(ctx.options->limits.max_vertices) +
                                  " (raise it with --max-vertices)",
                              ctx.at());
        const std::size_t welded = num_values - out.positions.size();
        if (welded > 0 && options.report_weld)
            ctx.report(Diagnostic::Kind::Repair,
                       "welded " + num(welded) + " duplicate positions of " + num(num_values) +
                           " (" + options.what +
                           " split points) into one vertex each for connectivity; other "
                           "attributes keep their own values per corner");
    } else {
        out.positions.resize(num_values);
        for (std::size_t i = 0; i < num_values; ++i) {
            out.positions[i] = {pos_values[3 * i], pos_values[3 * i + 1], pos_values[3 * i + 2]};
            vertex_of_value[i] = static_cast<std::uint32_t>(i);
        }
    }

    // vertex_of_point via the position mapping.
    std::vector<std::uint32_t> vertex_of_point(num_points);
    for (std::uint64_t p = 0; p < num_points; ++p) {
        const std::uint32_t v =
            pos->mapped_index(PointIndex(static_cast<std::uint32_t>(p))).value();
        if (v >= num_values)
            return make_error(ErrorCode::Parse,
                              options.what + " point " + num(p) + " maps to position " + num(v) +
                                  " of " + num(num_values),
                              ctx.at());
        vertex_of_point[p] = vertex_of_value[v];
    }

    out.indices.resize(num_faces * 3);
    for (std::uint64_t f = 0; f < num_faces; ++f) {
        const draco::Mesh::Face& face = in.face(draco::FaceIndex(static_cast<std::uint32_t>(f)));
        for (int k = 0; k < 3; ++k) {
            const std::uint32_t p = face[k].value();
            if (p >= num_points)
                return make_error(ErrorCode::Parse,
                                  options.what + " face " + num(f) + " corner " + num(k) +
                                      " uses point " + num(p) + " of " + num(num_points),
                                  ctx.at());
            out.indices[3 * f + k] = vertex_of_point[p];
        }
    }

    std::array<int, 16> seen{};
    for (int a = 0; a < in.num_attributes(); ++a) {
        const draco::PointAttribute* att = in.attribute(a);
        if (att == nullptr || att == pos) continue;
        Semantic sem = semantic_of(in, a, seen);
        const int comps = att->num_components();
        if (comps < 1 || comps > 4) {
            ctx.report(Diagnostic::Kind::Loss,
                       options.what + " attribute " + sem.name + " (unique id " +
                           num(att->unique_id()) + ") has " + num(comps) +
                           " components; meshpost carries 1 to 4, so it is not kept");
            continue;
        }
        MESHPOST_ASSIGN_OR_RETURN(std::vector<float> values,
                                  read_values(*att, comps, options.what + " " + sem.name, ctx));
        AttributeChannel ch;
        ch.name = std::move(sem.name);
        ch.kind = sem.kind;
        ch.components = static_cast<std::uint8_t>(comps);

        // Identical values become one (Draco's decoders do not deduplicate them, so
        // one normal can appear under many value indices around a vertex).
        const std::size_t raw_values = att->size();
        std::vector<std::uint32_t> canon;
        {
            const std::uint32_t distinct =
                number_equal_values(values.data(), raw_values, comps, canon);
            values = first_copies(values.data(), raw_values, comps, canon, distinct);
        }
        const std::size_t nvals = values.size() / static_cast<std::size_t>(comps);
        std::vector<std::uint32_t> point_value(num_points);
        for (std::uint64_t p = 0; p < num_points; ++p) {
            const std::uint32_t val =
                att->mapped_index(PointIndex(static_cast<std::uint32_t>(p))).value();
            if (val >= raw_values)
                return make_error(ErrorCode::Parse,
                                  options.what + " " + ch.name + ": point " + num(p) +
                                      " maps to value " + num(val) + " of " + num(raw_values),
                                  ctx.at());
            point_value[p] = canon[val];
        }

        // Per vertex if every point of a vertex uses the same value.
        std::vector<std::uint32_t> value_of_vertex(out.positions.size(), kInvalidIndex);
        bool per_vertex = true;
        for (std::uint64_t p = 0; p < num_points && per_vertex; ++p) {
            std::uint32_t& slot = value_of_vertex[vertex_of_point[p]];
            if (slot == kInvalidIndex)
                slot = point_value[p];
            else if (slot != point_value[p])
                per_vertex = false;
        }
        if (per_vertex) {
            bool identity = nvals == out.positions.size();
            for (std::size_t v = 0; v < value_of_vertex.size() && identity; ++v)
                identity = value_of_vertex[v] == v;
            if (identity) {
                ch.values = std::move(values);
            } else {
                ch.values.assign(out.positions.size() * static_cast<std::size_t>(comps), 0.0f);
                for (std::size_t v = 0; v < value_of_vertex.size(); ++v) {
                    if (value_of_vertex[v] == kInvalidIndex) continue;
                    std::memcpy(ch.values.data() + v * comps,
                                values.data() + std::size_t{value_of_vertex[v]} * comps,
                                sizeof(float) * static_cast<std::size_t>(comps));
                }
            }
            ch.binding = Binding::PerVertex;
        } else {
            ch.binding = Binding::PerCorner;
            ch.values = std::move(values);
            ch.indices.resize(num_faces * 3);
            for (std::uint64_t f = 0; f < num_faces; ++f) {
                const draco::Mesh::Face& face =
                    in.face(draco::FaceIndex(static_cast<std::uint32_t>(f)));
                for (int k = 0; k < 3; ++k) ch.indices[3 * f + k] = point_value[face[k].value()];
            }
        }
        out.attributes.push_back(std::move(ch));
    }
    return out;
}

namespace {

GeometryAttribute::Type draco_type(AttributeKind kind) {
    switch (kind) {
        case AttributeKind::Normal:
            return GeometryAttribute::NORMAL;
        case AttributeKind::TexCoord:
            return GeometryAttribute::TEX_COORD;
        case AttributeKind::Color:
            return GeometryAttribute::COLOR;
        case AttributeKind::Tangent:
            return GeometryAttribute::TANGENT;
        case AttributeKind::Joints:
            return GeometryAttribute::JOINTS;
        case AttributeKind::Weights:
            return GeometryAttribute::WEIGHTS;
        case AttributeKind::Id:
        case AttributeKind::MorphDelta:
        case AttributeKind::Generic:
            return GeometryAttribute::GENERIC;
    }
    return GeometryAttribute::GENERIC;
}

// For each value of `ch`, the first value with the same bits (its canonical index).
// Open addressing over a power-of-two table (one pass, no allocation per value).
std::vector<std::uint32_t> canonical_values(const AttributeChannel& ch) {
    const std::size_t n = ch.value_count();
    const std::size_t bytes = ch.components * sizeof(float);
    std::vector<std::uint32_t> canon(n);
    std::size_t size = 16;
    while (size < 2 * n) size *= 2;
    std::vector<std::uint32_t> table(size, kInvalidIndex);
    for (std::uint32_t i = 0; i < n; ++i) {
        const float* v = ch.values.data() + std::size_t{i} * ch.components;
        std::uint64_t h = 1469598103934665603ull;
        for (std::size_t c = 0; c < ch.components; ++c)
            h = (h ^ std::bit_cast<std::uint32_t>(v[c])) * 1099511628211ull;
        std::size_t slot = static_cast<std::size_t>(h ^ (h >> 29)) & (size - 1);
        while (true) {
            const std::uint32_t t = table[slot];
            if (t == kInvalidIndex) {
                table[slot] = i;
                canon[i] = i;
                break;
            }
            if (std::memcmp(ch.values.data() + std::size_t{t} * ch.components, v, bytes) == 0) {
                canon[i] = t;
                break;
            }
            slot = (slot + 1) & (size - 1);
        }
    }
    return canon;
}

// A mesh of `npoints` points whose corner c is point corner_point[c].
std::unique_ptr<draco::Mesh> mesh_with_faces(std::size_t npoints,
                                             std::span<const std::uint32_t> corner_point) {
    auto out = std::make_unique<draco::Mesh>();
    out->set_num_points(static_cast<std::uint32_t>(npoints));
    out->SetNumFaces(corner_point.size() / 3);
    for (std::size_t f = 0; f < corner_point.size() / 3; ++f) {
        draco::Mesh::Face face;
        for (int k = 0; k < 3; ++k) face[k] = PointIndex(corner_point[3 * f + k]);
        out->SetFace(draco::FaceIndex(static_cast<std::uint32_t>(f)), face);
    }
    return out;
}

// The position and channel attributes of `out`, whose points are given: point p
// is vertex (*point_vertex)[p] with channel i's value point_idx[p * nch + i], or,
// without point_vertex, point p is vertex p and every channel per vertex
// (identity maps).
void add_attributes(draco::Mesh& out, const Mesh& mesh,
                    const std::vector<const AttributeChannel*>& channels,
                    const ToDracoOptions& options, const std::vector<std::uint32_t>* point_vertex,
                    std::span<const std::uint32_t> point_idx) {
    const std::size_t nch = channels.size();
    const std::size_t npoints = out.num_points();
    const bool identity = point_vertex == nullptr;
    auto add = [&](GeometryAttribute::Type type, int comps, std::size_t nvals, const float* data,
                   auto&& value_of_point) -> draco::PointAttribute* {
        GeometryAttribute ga;
        ga.Init(type, nullptr, static_cast<std::uint8_t>(comps), draco::DT_FLOAT32, false,
                static_cast<std::int64_t>(sizeof(float)) * comps, 0);
        const int id = out.AddAttribute(ga, identity, static_cast<std::uint32_t>(nvals));
        draco::PointAttribute* att = out.attribute(id);
        for (std::size_t i = 0; i < nvals; ++i)
            att->SetAttributeValue(AttributeValueIndex(static_cast<std::uint32_t>(i)),
                                   data + i * static_cast<std::size_t>(comps));
        if (!identity)
            for (std::size_t p = 0; p < npoints; ++p)
                att->SetPointMapEntry(PointIndex(static_cast<std::uint32_t>(p)),
                                      AttributeValueIndex(value_of_point(p)));
        return att;
    };
    static_assert(sizeof(Vec3f) == 3 * sizeof(float));
    add(GeometryAttribute::POSITION, 3, mesh.positions.size(),
        reinterpret_cast<const float*>(mesh.positions.data()),
        [&](std::size_t p) { return (*point_vertex)[p]; });
    for (std::size_t i = 0; i < nch; ++i) {
        const AttributeChannel& ch = *channels[i];
        draco::PointAttribute* att =
            add(draco_type(ch.kind), ch.components, ch.value_count(), ch.values.data(),
                [&](std::size_t p) { return point_idx[p * nch + i]; });
        const bool extended = ch.kind == AttributeKind::Tangent ||
                              ch.kind == AttributeKind::Joints || ch.kind == AttributeKind::Weights;
        if ((ch.kind == AttributeKind::Generic || ch.kind == AttributeKind::Id ||
             ch.kind == AttributeKind::MorphDelta || (extended && options.name_extended_types)) &&
            !ch.name.empty()) {
            auto md = std::make_unique<draco::AttributeMetadata>();
            md->AddEntryString("name", ch.name);
            const int att_id = out.GetAttributeIdByUniqueId(att->unique_id());
            out.AddAttributeMetadata(att_id, std::move(md));
        }
    }
}

}  // namespace

PointSplit split_points(const Mesh& mesh, std::span<const AttributeChannel* const> channels,
                        bool keep_unreferenced_vertices,
                        std::span<const std::vector<std::uint32_t>> canon) {
    const std::size_t nch = channels.size();
    const std::size_t corners = mesh.indices.size();
    const std::size_t nverts = mesh.positions.size();
    // Points: unique (vertex, channel indices...) per corner. Chains of points per
    // vertex keep the search local and the numbering in corner order.
    std::vector<std::uint32_t> point_vertex;
    std::vector<std::uint32_t> point_idx;  // nch per point
    std::vector<std::uint32_t> corner_point(corners);
    std::vector<std::uint32_t> head(nverts, kInvalidIndex), next;
    std::vector<std::uint32_t> key(nch);
    for (std::size_t c = 0; c < corners; ++c) {
        const std::uint32_t v = mesh.indices[c];
        for (std::size_t i = 0; i < nch; ++i) {
            key[i] = detail::value_index(mesh, *channels[i], c);
            if (i < canon.size() && !canon[i].empty()) key[i] = canon[i][key[i]];
        }
        std::uint32_t found = kInvalidIndex;
        for (std::uint32_t p = head[v]; p != kInvalidIndex; p = next[p]) {
            if (nch == 0 ||
                std::memcmp(&point_idx[p * nch], key.data(), nch * sizeof(std::uint32_t)) == 0) {
                found = p;
                break;
            }
        }
        if (found == kInvalidIndex) {
            found = static_cast<std::uint32_t>(point_vertex.size());
            point_vertex.push_back(v);
            point_idx.insert(point_idx.end(), key.begin(), key.end());
            next.push_back(head[v]);
            head[v] = found;
        }
        corner_point[c] = found;
    }
    // Renumber: points of vertex 0 first (in corner order), then vertex 1, ...;
    // unreferenced vertices get a point in their place when kept.
    const std::size_t created = point_vertex.size();
    std::vector<std::uint32_t> start(nverts + 1, 0);
    for (std::size_t p = 0; p < created; ++p) ++start[point_vertex[p] + 1];
    if (keep_unreferenced_vertices)
        for (std::size_t v = 0; v < nverts; ++v)
            if (head[v] == kInvalidIndex) ++start[v + 1];
    for (std::size_t v = 0; v < nverts; ++v) start[v + 1] += start[v];
    const std::size_t total = start[nverts];
    std::vector<std::uint32_t> new_id(created);
    std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
    for (std::size_t p = 0; p < created; ++p) new_id[p] = fill[point_vertex[p]]++;
    PointSplit out;
    out.point_vertex.resize(total);
    out.point_idx.resize(total * nch);
    for (std::size_t p = 0; p < created; ++p) {
        out.point_vertex[new_id[p]] = point_vertex[p];
        for (std::size_t i = 0; i < nch; ++i)
            out.point_idx[new_id[p] * nch + i] = point_idx[p * nch + i];
    }
    if (keep_unreferenced_vertices)
        for (std::uint32_t v = 0; v < nverts; ++v) {
            if (head[v] != kInvalidIndex) continue;
            const std::uint32_t p = fill[v]++;
            out.point_vertex[p] = v;
            for (std::size_t i = 0; i < nch; ++i)
                out.point_idx[p * nch + i] = channels[i]->binding == Binding::PerVertex ? v : 0;
        }
    for (std::uint32_t& cp : corner_point) cp = new_id[cp];
    out.corner_point = std::move(corner_point);
    return out;
}

Result<std::unique_ptr<draco::Mesh>> mesh_to_draco(const Mesh& mesh,
                                                   const ToDracoOptions& options) {
    MESHPOST_TRY(validate(mesh));
    std::vector<const AttributeChannel*> channels;
    for (const AttributeChannel& ch : mesh.attributes)
        if (ch.value_count() > 0) channels.push_back(&ch);
    const std::size_t nch = channels.size();
    const std::size_t nverts = mesh.positions.size();

    // Every channel per vertex, and every vertex a point (kept, or used by a face):
    // then the points are the vertices in order, and every attribute maps to them
    // identically. The search below and the point maps would give the same, with
    // some 60 bytes a vertex of temporaries (130 MB for a 4.4M-face mesh).
    bool identity = std::all_of(channels.begin(), channels.end(), [](const AttributeChannel* ch) {
        return ch->binding == Binding::PerVertex;
    });
    if (identity && !options.keep_unreferenced_vertices) {
        std::vector<bool> used(nverts);
        for (const std::uint32_t v : mesh.indices) used[v] = true;
        identity = std::find(used.begin(), used.end(), false) == used.end();
    }
    if (identity) {
        auto out = mesh_with_faces(nverts, mesh.indices);
        add_attributes(*out, mesh, channels, options, nullptr, {});
        return out;
    }

    std::vector<std::vector<std::uint32_t>> canon(nch);
    if (options.weld_equal_values)
        for (std::size_t i = 0; i < nch; ++i)
            if (channels[i]->binding != Binding::PerVertex)
                canon[i] = canonical_values(*channels[i]);
    const PointSplit split =
        split_points(mesh, channels, options.keep_unreferenced_vertices, canon);
    const std::vector<std::uint32_t>& point_vertex = split.point_vertex;
    const std::vector<std::uint32_t>& point_idx = split.point_idx;
    const std::vector<std::uint32_t>& corner_point = split.corner_point;
    auto out = mesh_with_faces(point_vertex.size(), corner_point);
    add_attributes(*out, mesh, channels, options, &point_vertex, point_idx);
    return out;
}

}  // namespace meshpost::detail
