// SPDX-License-Identifier: Apache-2.0
// Plain glTF triangle primitives read from their accessors; see gltf_direct.h.
//
// What Draco 1.5.5's GltfDecoder does to a plain primitive in scene mode, and so
// what this file does (byte-identical meshes, checked against the Draco path):
// - corners in index order (implicit indices 0..n-1 without an indices accessor),
//   floor(count / 3) faces;
// - POSITION and NORMAL multiplied, in double, by an identity matrix (which turns
//   -0.0 into +0.0), NORMAL then normalized in double;
// - TEXCOORD_0 and TEXCOORD_1: v becomes 1.0 - v (computed in double);
// - COLOR_0 kept in its component type, with the accessor's normalized flag;
// - attributes added in name order (tinygltf's std::map), names it does not know
//   skipped;
// - the triangle soup deduplicated: attribute values and points in order of
//   first use, so vertices no index uses are gone.
// A draco::Mesh laid out as that result (points in order of first use, identity
// mappings) goes through the same mesh_from_draco as every Draco mesh.
#include "io/gltf/gltf_direct.h"

#include <draco/attributes/point_attribute.h>
#include <draco/mesh/mesh.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstring>
#include <map>
#include <memory>
#include <random>
#include <string>
#include <tuple>
#include <utility>

#include "io/draco/draco_convert.h"
#include "io/gltf/gltf_json.h"

namespace meshpost::detail {
namespace {

using json = nlohmann::json;
using gltf::component_size;
using gltf::get_u64;
using gltf::type_components;

constexpr std::uint64_t kFloat = 5126, kUByte = 5121, kUShort = 5123, kUInt = 5125;
// Placeholder ids are floats: exact below 2^24.
constexpr std::size_t kMaxDirect = std::size_t{1} << 24;

// v flipped between glTF's top-left and Draco's bottom-left origin, in double as
// Draco's decoder and encoder compute it.
float flip_v(float v) { return static_cast<float>(1.0 - static_cast<double>(v)); }

// A placeholder mark (y, z): integers in [2^20, 2^20 + 2^22), exact floats, and so
// are they plus one.
std::pair<float, float> draw_mark() {
    std::random_device rd;
    return {static_cast<float>((1u << 20) + rd() % (1u << 22)),
            static_cast<float>((1u << 20) + rd() % (1u << 22))};
}

// The 3 positions of placeholder `id`: the first one carries the mark.
std::array<float, 9> placeholder_triangle(std::uint32_t id, float y, float z) {
    const auto f = static_cast<float>(id);
    return {f, y, z, f, y + 1.0f, z, f, y, z + 1.0f};
}

// The id position `v` names, if it carries the mark (y, z) and names one of
// `count` meshes.
std::optional<std::uint32_t> marked_id(const std::array<float, 3>& v, float y, float z,
                                       std::size_t count) {
    if (v[1] != y || v[2] != z || !(v[0] >= 0.0f) || v[0] >= static_cast<float>(count))
        return std::nullopt;
    return static_cast<std::uint32_t>(v[0]);
}

// An accessor's elements in a buffer.
struct Elements {
    const std::uint8_t* base = nullptr;
    std::uint64_t stride = 0, count = 0, ctype = 0, components = 0;
    bool normalized = false;
};

// nullopt when the accessor is anything this path does not read as Draco does.
std::optional<Elements> elements(const json& doc, const json& index,
                                 std::span<const std::vector<std::uint8_t>> buffers) {
    if (!index.is_number_unsigned() || !doc.contains("accessors")) return std::nullopt;
    const json& accessors = doc["accessors"];
    if (!accessors.is_array() || index.get<std::uint64_t>() >= accessors.size())
        return std::nullopt;
    const json& a = accessors[index.get<std::size_t>()];
    if (!a.is_object() || a.contains("sparse") || !a.contains("bufferView") ||
        !a.contains("type") || !a["type"].is_string())
        return std::nullopt;
    const std::string type = a["type"].get<std::string>();
    if (type != "SCALAR" && type != "VEC2" && type != "VEC3" && type != "VEC4")
        return std::nullopt;  // matrices have column padding, and Draco refuses them
    Elements e;
    e.ctype = get_u64(a, "componentType");
    e.components = type_components(type);
    const std::uint64_t csize = component_size(e.ctype);
    const std::uint64_t elem = csize * e.components;
    if (elem == 0 || e.components > 4) return std::nullopt;
    if (a.contains("normalized")) {
        if (!a["normalized"].is_boolean()) return std::nullopt;
        e.normalized = a["normalized"].get<bool>();
    }
    const std::uint64_t v = get_u64(a, "bufferView", ~0ull);
    if (!doc.contains("bufferViews") || v >= doc["bufferViews"].size()) return std::nullopt;
    const json& bv = doc["bufferViews"][v];
    const std::uint64_t buf = get_u64(bv, "buffer", ~0ull);
    if (buf >= buffers.size()) return std::nullopt;
    const std::uint64_t declared = get_u64(bv, "byteStride");
    // tinygltf refuses a stride that is not a multiple of the component size.
    if (declared != 0 && (declared < elem || declared % csize != 0)) return std::nullopt;
    e.stride = declared != 0 ? declared : elem;
    e.count = get_u64(a, "count");
    const std::vector<std::uint8_t>& data = buffers[buf];
    const std::uint64_t view_off = get_u64(bv, "byteOffset"), acc_off = get_u64(a, "byteOffset");
    if (view_off > data.size() || acc_off > data.size()) return std::nullopt;
    const std::uint64_t off = view_off + acc_off;
    if (e.count == 0 || data.size() < elem || off > data.size() - elem ||
        (data.size() - elem - off) / e.stride < e.count - 1)
        return std::nullopt;
    e.base = data.data() + off;
    return e;
}

// The vertex of corner c: element c of the indices accessor (UNSIGNED_BYTE, _SHORT
// or _INT, csize bytes), or c itself for a primitive without one.
std::uint32_t corner_index(const std::optional<Elements>& idx, std::uint64_t csize,
                           std::uint64_t c) {
    if (!idx) return static_cast<std::uint32_t>(c);
    const std::uint8_t* at = idx->base + c * idx->stride;
    if (csize == 1) return at[0];
    if (csize == 2) {
        std::uint16_t s;
        std::memcpy(&s, at, 2);
        return s;
    }
    std::uint32_t v = 0;
    if (csize == 4) std::memcpy(&v, at, 4);
    return v;
}

enum class Conversion { Position, Normal, TexCoord, Raw, Dequantize };

struct Target {
    draco::GeometryAttribute::Type type;
    Conversion conversion;
    draco::DataType data_type;
};

// How Draco's glTF decoder reads attribute `name`: nullopt if this path does not
// do it the same way (tangents, joints, weights, feature ids, integer positions
// or texture coordinates...), INVALID if Draco skips the name.
constexpr std::uint64_t kByte = 5120, kShort = 5122;

// KHR_mesh_quantization (issue #21): the integer forms the extension allows for
// POSITION (any of the four, normalized or not), NORMAL (normalized signed) and
// TEXCOORD_n (normalized, or unsigned/signed integers), read as floats (the node
// transforms dequantize). Draco's decoder refuses the extension, so these are read
// here or not at all.
std::optional<Target> quantized_target_of(const std::string& name, const Elements& e) {
    using GA = draco::GeometryAttribute;
    const bool small_int =
        e.ctype == kByte || e.ctype == kUByte || e.ctype == kShort || e.ctype == kUShort;
    if (!small_int) return std::nullopt;
    if (name == "POSITION" && e.components == 3)
        return Target{GA::POSITION, Conversion::Dequantize, draco::DT_FLOAT32};
    if (name == "NORMAL" && e.components == 3 && e.normalized &&
        (e.ctype == kByte || e.ctype == kShort))
        return Target{GA::NORMAL, Conversion::Dequantize, draco::DT_FLOAT32};
    if ((name == "TEXCOORD_0" || name == "TEXCOORD_1") && e.components == 2)
        return Target{GA::TEX_COORD, Conversion::Dequantize, draco::DT_FLOAT32};
    return std::nullopt;
}

// One component of an integer accessor as a float: normalized per glTF 2.0 §3.11
// (signed: max(c / (2^(b-1) - 1), -1); unsigned: c / (2^b - 1)), else the integer.
double dequantized(const std::uint8_t* at, std::uint64_t ctype, bool normalized) {
    switch (ctype) {
        case kByte: {
            const auto v = static_cast<std::int8_t>(at[0]);
            return normalized ? std::max(v / 127.0, -1.0) : v;
        }
        case kUByte:
            return normalized ? at[0] / 255.0 : at[0];
        case kShort: {
            std::int16_t v;
            std::memcpy(&v, at, 2);
            return normalized ? std::max(v / 32767.0, -1.0) : v;
        }
        default: {
            std::uint16_t v;
            std::memcpy(&v, at, 2);
            return normalized ? v / 65535.0 : v;
        }
    }
}

std::optional<Target> target_of(const std::string& name, const Elements& e,
                                bool mesh_quantization) {
    using GA = draco::GeometryAttribute;
    const bool is_float = e.ctype == kFloat && !e.normalized;
    if (mesh_quantization && !is_float)
        if (auto t = quantized_target_of(name, e)) return t;
    if (name == "POSITION" || name == "NORMAL") {
        if (!is_float || e.components != 3) return std::nullopt;
        return Target{name == "POSITION" ? GA::POSITION : GA::NORMAL,
                      name == "POSITION" ? Conversion::Position : Conversion::Normal,
                      draco::DT_FLOAT32};
    }
    if (name == "TEXCOORD_0" || name == "TEXCOORD_1") {
        if (!is_float || e.components != 2) return std::nullopt;
        return Target{GA::TEX_COORD, Conversion::TexCoord, draco::DT_FLOAT32};
    }
    if (name == "COLOR_0") {
        if (e.components != 3 && e.components != 4) return std::nullopt;
        if (e.ctype == kFloat) return Target{GA::COLOR, Conversion::Raw, draco::DT_FLOAT32};
        if (e.ctype == kUByte) return Target{GA::COLOR, Conversion::Raw, draco::DT_UINT8};
        if (e.ctype == kUShort) return Target{GA::COLOR, Conversion::Raw, draco::DT_UINT16};
        return std::nullopt;
    }
    if (name == "TANGENT" || name == "JOINTS_0" || name == "WEIGHTS_0" || name.starts_with("_"))
        return std::nullopt;
    return Target{GA::INVALID, Conversion::Raw, draco::DT_INVALID};
}

// Eigen's (identity 4x4) * (x, y, z, 1) for component r, summed in Eigen's order.
double identity_row(const std::array<double, 3>& v, int r) {
    double sum = 0.0;
    for (int c = 0; c < 3; ++c) {
        const double term = (c == r ? 1.0 : 0.0) * v[static_cast<std::size_t>(c)];
        sum = c == 0 ? term : sum + term;
    }
    return sum + 0.0 * 1.0;
}

void convert(Conversion conversion, const Elements& e, const std::uint8_t* src, std::uint64_t bytes,
             std::uint8_t* dst, draco::GeometryAttribute::Type type) {
    switch (conversion) {
        case Conversion::Dequantize: {
            const std::uint64_t csize = component_size(e.ctype);
            std::array<double, 3> d{};
            for (std::uint64_t c = 0; c < e.components && c < 3; ++c)
                d[c] = dequantized(src + c * csize, e.ctype, e.normalized);
            if (type == draco::GeometryAttribute::NORMAL) {
                const double n = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
                if (n > 0.0)
                    for (double& x : d) x /= n;
            }
            if (type == draco::GeometryAttribute::TEX_COORD) d[1] = 1.0 - d[1];
            std::array<float, 3> f{static_cast<float>(d[0]), static_cast<float>(d[1]),
                                   static_cast<float>(d[2])};
            std::memcpy(dst, f.data(), sizeof(float) * e.components);
            return;
        }
        case Conversion::Raw:
            std::memcpy(dst, src, bytes);
            return;
        case Conversion::TexCoord: {
            std::array<float, 2> uv;
            std::memcpy(uv.data(), src, sizeof uv);
            uv[1] = flip_v(uv[1]);
            std::memcpy(dst, uv.data(), sizeof uv);
            return;
        }
        case Conversion::Position:
        case Conversion::Normal: {
            std::array<float, 3> f;
            std::memcpy(f.data(), src, sizeof f);
            const std::array<double, 3> d{f[0], f[1], f[2]};
            std::array<double, 3> out{identity_row(d, 0), identity_row(d, 1), identity_row(d, 2)};
            if (conversion == Conversion::Normal) {
                const double n2 = out[0] * out[0] + out[1] * out[1] + out[2] * out[2];
                if (n2 > 0.0) {
                    const double n = std::sqrt(n2);
                    for (double& x : out) x = x / n;
                }
            }
            for (int c = 0; c < 3; ++c)
                f[static_cast<std::size_t>(c)] =
                    static_cast<float>(out[static_cast<std::size_t>(c)]);
            std::memcpy(dst, f.data(), sizeof f);
            return;
        }
    }
}

// The primitive as Draco would decode it, or null to leave it to Draco.
// `position_step`: the grid step of an integer POSITION (KHR_mesh_quantization), else 0.
std::unique_ptr<draco::Mesh> read_primitive(const json& doc, const json& prim,
                                            std::span<const std::vector<std::uint8_t>> buffers,
                                            bool mesh_quantization, double& position_step) {
    position_step = 0;
    if (!prim.is_object() || !prim.contains("attributes") || !prim["attributes"].is_object())
        return nullptr;
    if (prim.contains("mode") &&
        !(prim["mode"].is_number_unsigned() && prim["mode"].get<std::uint64_t>() == 4))
        return nullptr;
    if (prim.contains("extensions")) {
        const json& ext = prim["extensions"];
        if (!ext.is_object()) return nullptr;
        for (const auto& [name, value] : ext.items())
            if (name != "KHR_materials_variants") return nullptr;
    }
    const json& attributes = prim["attributes"];
    if (!attributes.contains("POSITION")) return nullptr;
    const std::optional<Elements> pos = elements(doc, attributes["POSITION"], buffers);
    if (!pos) return nullptr;
    const std::uint64_t n = pos->count;
    if (n > 0xfffffffeull) return nullptr;

    // Every attribute first: any that Draco reads differently leaves the whole
    // primitive to Draco.
    std::vector<std::pair<Target, Elements>> channels;
    for (const auto& [name, index] : attributes.items()) {
        const std::optional<Elements> e = elements(doc, index, buffers);
        if (!e || e->count != n) return nullptr;
        const std::optional<Target> t = target_of(name, *e, mesh_quantization);
        if (!t) return nullptr;
        if (name == "POSITION" && t->conversion == Conversion::Dequantize) {
            const double full = e->ctype == kByte    ? 127.0
                                : e->ctype == kUByte ? 255.0
                                : e->ctype == kShort ? 32767.0
                                                     : 65535.0;
            position_step = e->normalized ? 1.0 / full : 1.0;
        }
        if (t->type != draco::GeometryAttribute::INVALID) channels.emplace_back(*t, *e);
    }

    std::optional<Elements> idx;
    std::uint64_t corners = n;
    if (prim.contains("indices")) {
        idx = elements(doc, prim["indices"], buffers);
        if (!idx || idx->components != 1 ||
            (idx->ctype != kUByte && idx->ctype != kUShort && idx->ctype != kUInt))
            return nullptr;
        corners = idx->count;
    }
    const std::uint64_t faces = corners / 3;
    if (faces == 0 || faces > 0x7fffffffull) return nullptr;

    // Points in order of first use.
    constexpr std::uint32_t kNone = 0xffffffffu;
    std::vector<std::uint32_t> point_of(static_cast<std::size_t>(n), kNone);
    std::vector<std::uint32_t> vertex_of_point;
    auto dm = std::make_unique<draco::Mesh>();
    dm->SetNumFaces(static_cast<std::size_t>(faces));
    const std::uint64_t csize = idx ? component_size(idx->ctype) : 0;
    for (std::uint64_t f = 0; f < faces; ++f) {
        draco::Mesh::Face face;
        for (std::uint64_t k = 0; k < 3; ++k) {
            const std::uint32_t v = corner_index(idx, csize, 3 * f + k);
            if (v >= n) return nullptr;  // the checking pass reports it
            std::uint32_t& p = point_of[v];
            if (p == kNone) {
                p = static_cast<std::uint32_t>(vertex_of_point.size());
                vertex_of_point.push_back(v);
            }
            face[k] = draco::PointIndex(p);
        }
        dm->SetFace(draco::FaceIndex(static_cast<std::uint32_t>(f)), face);
    }
    const auto points = static_cast<std::uint32_t>(vertex_of_point.size());
    dm->set_num_points(points);

    for (const auto& [t, e] : channels) {
        const auto comps = static_cast<std::uint8_t>(e.components);
        const auto bytes = static_cast<std::uint64_t>(draco::DataTypeLength(t.data_type)) * comps;
        const std::uint64_t in_bytes =
            t.conversion == Conversion::Dequantize ? component_size(e.ctype) * comps : bytes;
        draco::GeometryAttribute ga;
        ga.Init(t.type, nullptr, comps, t.data_type, e.normalized, static_cast<std::int64_t>(bytes),
                0);
        const int id = dm->AddAttribute(ga, true, points);
        draco::PointAttribute* pa = dm->attribute(id);
        for (std::uint32_t p = 0; p < points; ++p)
            convert(t.conversion, e, e.base + std::uint64_t{vertex_of_point[p]} * e.stride,
                    in_bytes, pa->GetAddress(draco::AttributeValueIndex(p)), t.type);
    }
    return dm;
}

}  // namespace

Result<DirectGeometry> take_plain_primitives(json& doc,
                                             std::span<const std::vector<std::uint8_t>> buffers,
                                             std::uint64_t buffer_index, const ReadContext& ctx) {
    DirectGeometry g;
    if (!doc.contains("meshes") || !doc["meshes"].is_array()) return g;
    std::tie(g.mark_y, g.mark_z) = draw_mark();
    auto uses = [&](const char* list, const char* ext) {
        if (!doc.contains(list) || !doc[list].is_array()) return false;
        return std::find(doc[list].begin(), doc[list].end(), json(ext)) != doc[list].end();
    };
    const bool mesh_quantization = uses("extensionsUsed", "KHR_mesh_quantization") ||
                                   uses("extensionsRequired", "KHR_mesh_quantization");
    bool all_taken = true;  // every primitive Draco would decode is read here
    std::map<std::string, std::uint64_t> accessor_of;  // primitive signature -> placeholder
    std::vector<json> new_accessors;
    const std::uint64_t first_accessor = doc.contains("accessors") ? doc["accessors"].size() : 0;
    const std::uint64_t view = doc.contains("bufferViews") ? doc["bufferViews"].size() : 0;
    // Draco decodes only the meshes its scenes' nodes reach; so does this (the
    // checking pass has ruled out cycles and second parents).
    std::vector<bool> reached(doc["meshes"].size(), !doc.contains("scenes"));
    if (doc.contains("scenes") && doc["scenes"].is_array() && doc.contains("nodes") &&
        doc["nodes"].is_array()) {
        const json& nodes = doc["nodes"];
        std::vector<std::uint64_t> stack;
        for (const json& sc : doc["scenes"])
            if (sc.is_object() && sc.contains("nodes") && sc["nodes"].is_array())
                for (const json& n : sc["nodes"])
                    if (n.is_number_unsigned()) stack.push_back(n.get<std::uint64_t>());
        std::vector<bool> seen(nodes.size(), false);
        while (!stack.empty()) {
            const std::uint64_t n = stack.back();
            stack.pop_back();
            if (n >= nodes.size() || seen[n] || !nodes[n].is_object()) continue;
            seen[n] = true;
            const std::uint64_t m = get_u64(nodes[n], "mesh", ~0ull);
            if (m < reached.size()) reached[m] = true;
            if (nodes[n].contains("children") && nodes[n]["children"].is_array())
                for (const json& c : nodes[n]["children"])
                    if (c.is_number_unsigned()) stack.push_back(c.get<std::uint64_t>());
        }
    }
    for (std::size_t mi = 0; mi < doc["meshes"].size(); ++mi) {
        json& mesh = doc["meshes"][mi];
        if (!reached[mi] || !mesh.is_object() || !mesh.contains("primitives") ||
            !mesh["primitives"].is_array())
            continue;
        for (json& prim : mesh["primitives"]) {
            if (!prim.is_object() || !prim.contains("attributes")) continue;
            // Draco gives primitives with the same accessors one mesh.
            // As tinygltf sees it: mode 4 when absent, no extensions when empty.
            std::string signature = prim["attributes"].dump() + "|" +
                                    (prim.contains("indices") ? prim["indices"].dump() : "") + "|" +
                                    (prim.contains("mode") ? prim["mode"].dump() : "4");
            if (prim.contains("extensions") && !prim["extensions"].empty())
                signature += "|" + prim["extensions"].dump();
            auto it = accessor_of.find(signature);
            if (it == accessor_of.end()) {
                if (g.meshes.size() >= kMaxDirect) {  // ids must stay exact floats
                    all_taken = false;
                    continue;
                }
                double step = 0;
                const std::unique_ptr<draco::Mesh> dm =
                    read_primitive(doc, prim, buffers, mesh_quantization, step);
                if (!dm) {
                    all_taken = false;
                    continue;
                }
                FromDracoOptions opt;
                opt.what = "glTF primitive";
                opt.weld_duplicate_positions = true;
                opt.report_weld = false;
                MESHPOST_ASSIGN_OR_RETURN(Mesh m, mesh_from_draco(*dm, ctx, opt));
                // Integer positions: a grid of this step in the mesh's own coordinates
                // (the cells of the original values; no range, so no Draco-style grid).
                if (step > 0) m.quantization.step = step;
                const std::array<float, 9> tri = placeholder_triangle(
                    static_cast<std::uint32_t>(g.meshes.size()), g.mark_y, g.mark_z);
                g.meshes.push_back(std::move(m));
                const std::uint64_t offset = g.placeholder_bytes.size();
                g.placeholder_bytes.resize(offset + sizeof tri);
                std::memcpy(g.placeholder_bytes.data() + offset, tri.data(), sizeof tri);
                new_accessors.push_back(json{{"bufferView", view},
                                             {"byteOffset", offset},
                                             {"componentType", kFloat},
                                             {"count", 3},
                                             {"type", "VEC3"}});
                it =
                    accessor_of.emplace(signature, first_accessor + new_accessors.size() - 1).first;
            }
            prim["attributes"] = json{{"POSITION", it->second}};
            prim.erase("indices");
        }
    }
    // Draco's decoder refuses KHR_mesh_quantization: when every primitive it would
    // decode is read here (as floats), the document it sees no longer uses it.
    if (mesh_quantization && all_taken && !g.meshes.empty())
        for (const char* list : {"extensionsUsed", "extensionsRequired"})
            if (doc.contains(list) && doc[list].is_array()) {
                json kept = json::array();
                for (const json& e : doc[list])
                    if (e != json("KHR_mesh_quantization")) kept.push_back(e);
                if (kept.empty())
                    doc.erase(list);
                else
                    doc[list] = std::move(kept);
            }
    if (g.meshes.empty()) return g;
    if (!doc.contains("accessors")) doc["accessors"] = json::array();
    for (json& a : new_accessors) doc["accessors"].push_back(std::move(a));
    if (!doc.contains("bufferViews")) doc["bufferViews"] = json::array();
    doc["bufferViews"].push_back(json{
        {"buffer", buffer_index}, {"byteOffset", 0}, {"byteLength", g.placeholder_bytes.size()}});
    return g;
}

std::uint64_t position_set_fingerprint(std::vector<std::array<std::uint32_t, 3>> points,
                                       std::uint64_t faces) {
    for (auto& p : points)
        for (std::uint32_t& c : p)
            if (c == 0x80000000u) c = 0;  // -0.0 as +0.0 (Draco's identity transform)
    std::sort(points.begin(), points.end());
    points.erase(std::unique(points.begin(), points.end()), points.end());
    std::uint64_t h = 1469598103934665603ull;
    auto mix = [&](const void* data, std::size_t n) {
        const auto* b = static_cast<const std::uint8_t*>(data);
        for (std::size_t i = 0; i < n; ++i) h = (h ^ b[i]) * 1099511628211ull;
    };
    mix(&faces, sizeof faces);
    mix(points.data(), points.size() * sizeof(points[0]));
    return h;
}

std::optional<std::uint64_t> plain_position_fingerprint(
    const json& doc, const json& prim, std::span<const std::vector<std::uint8_t>> buffers) {
    if (!prim.is_object() || !prim.contains("attributes") || !prim["attributes"].is_object() ||
        !prim["attributes"].contains("POSITION"))
        return std::nullopt;
    const std::optional<Elements> pos = elements(doc, prim["attributes"]["POSITION"], buffers);
    if (!pos || pos->ctype != kFloat || pos->normalized || pos->components != 3)
        return std::nullopt;
    std::optional<Elements> idx;
    std::uint64_t corners = pos->count;
    if (prim.contains("indices")) {
        idx = elements(doc, prim["indices"], buffers);
        if (!idx || idx->components != 1 ||
            (idx->ctype != kUByte && idx->ctype != kUShort && idx->ctype != kUInt))
            return std::nullopt;
        corners = idx->count;
    }
    const std::uint64_t faces = corners / 3;
    std::vector<std::array<std::uint32_t, 3>> points;
    points.reserve(static_cast<std::size_t>(3 * faces));
    const std::uint64_t csize = idx ? component_size(idx->ctype) : 0;
    for (std::uint64_t c = 0; c < 3 * faces; ++c) {
        const std::uint32_t v = corner_index(idx, csize, c);
        if (v >= pos->count) return std::nullopt;
        std::array<std::uint32_t, 3> p;
        std::memcpy(p.data(), pos->base + std::uint64_t{v} * pos->stride, sizeof p);
        points.push_back(p);
    }
    return position_set_fingerprint(std::move(points), faces);
}

namespace {

// The first of dm's first three positions that carries the mark (y, z).
std::optional<std::array<float, 3>> marked_position(const draco::Mesh& dm, float y, float z) {
    const draco::PointAttribute* pos = dm.GetNamedAttribute(draco::GeometryAttribute::POSITION);
    if (pos == nullptr || pos->num_components() != 3 || pos->data_type() != draco::DT_FLOAT32)
        return std::nullopt;
    for (std::uint32_t i = 0;
         i < std::min<std::uint32_t>(3, static_cast<std::uint32_t>(pos->size())); ++i) {
        std::array<float, 3> v;
        pos->GetValue(draco::AttributeValueIndex(i), v.data());
        if (v[1] == y && v[2] == z) return v;
    }
    return std::nullopt;
}

}  // namespace

bool looks_like_placeholder(const draco::Mesh& dm, const DirectGeometry& g) {
    return !g.meshes.empty() && marked_position(dm, g.mark_y, g.mark_z).has_value();
}

std::optional<std::uint32_t> placeholder_id(const draco::Mesh& dm, const DirectGeometry& g) {
    const draco::PointAttribute* pos = dm.GetNamedAttribute(draco::GeometryAttribute::POSITION);
    if (g.meshes.empty() || dm.num_faces() != 1 || dm.num_attributes() != 1 || pos == nullptr ||
        pos->size() != 3)
        return std::nullopt;
    const auto v = marked_position(dm, g.mark_y, g.mark_z);
    if (!v) return std::nullopt;
    return marked_id(*v, g.mark_y, g.mark_z, g.meshes.size());
}

}  // namespace meshpost::detail

// ---------------------------------------------------------------------------
// The writer's side.

namespace meshpost::detail {
namespace {

using GA = draco::GeometryAttribute;

// The attribute of a direct mesh that glTF attribute `name` is written from,
// as GltfEncoder::AddDracoMesh names them.
const draco::PointAttribute* source_of(const draco::Mesh& dm, const std::string& name) {
    if (name == "POSITION") return dm.GetNamedAttribute(GA::POSITION);
    if (name == "NORMAL") return dm.GetNamedAttribute(GA::NORMAL);
    if (name == "COLOR_0") return dm.GetNamedAttribute(GA::COLOR);
    if (name == "TEXCOORD_0") return dm.GetNamedAttribute(GA::TEX_COORD, 0);
    if (name == "TEXCOORD_1") return dm.GetNamedAttribute(GA::TEX_COORD, 1);
    return nullptr;
}

// GltfAsset::UnsignedIntComponentType: 0xff and 0xffff are primitive restart.
std::uint64_t index_component_type(std::uint32_t max_index) {
    return max_index < 0xffu ? kUByte : max_index < 0xffffu ? kUShort : kUInt;
}

}  // namespace

DirectOutput::DirectOutput() { std::tie(mark_y, mark_z) = draw_mark(); }

bool directly_writable(const draco::Mesh& dm) {
    if (dm.num_faces() == 0 || dm.num_points() == 0) return false;
    int positions = 0, normals = 0, colours = 0, texcoords = 0;
    for (int a = 0; a < dm.num_attributes(); ++a) {
        const draco::PointAttribute* att = dm.attribute(a);
        if (att == nullptr || att->data_type() != draco::DT_FLOAT32 || att->size() == 0)
            return false;
        const int c = att->num_components();
        switch (att->attribute_type()) {
            case GA::POSITION:
                if (c != 3 || ++positions > 1) return false;
                break;
            case GA::NORMAL:
                if (c != 3 || ++normals > 1) return false;
                break;
            case GA::COLOR:
                if ((c != 3 && c != 4) || ++colours > 1) return false;
                break;
            case GA::TEX_COORD:
                // GltfEncoder reorders texture coordinates by "attribute_name" metadata.
                if (c != 2 || ++texcoords > 2 || dm.GetAttributeMetadataByAttributeId(a) != nullptr)
                    return false;
                break;
            default:
                return false;
        }
    }
    return positions == 1;
}

std::unique_ptr<draco::Mesh> write_placeholder(const draco::Mesh& dm, std::uint32_t id,
                                               const DirectOutput& out) {
    auto p = std::make_unique<draco::Mesh>();
    p->set_num_points(3);
    p->SetNumFaces(1);
    p->SetFace(draco::FaceIndex(0),
               {draco::PointIndex(0), draco::PointIndex(1), draco::PointIndex(2)});
    p->SetName(dm.GetName());
    const std::array<float, 9> tri = placeholder_triangle(id, out.mark_y, out.mark_z);
    for (int a = 0; a < dm.num_attributes(); ++a) {
        const draco::PointAttribute* att = dm.attribute(a);
        const int comps = att->num_components();
        draco::GeometryAttribute ga;
        ga.Init(att->attribute_type(), nullptr, static_cast<std::uint8_t>(comps), att->data_type(),
                att->normalized(), static_cast<std::int64_t>(sizeof(float)) * comps, 0);
        draco::PointAttribute* pa = p->attribute(p->AddAttribute(ga, true, 3));
        for (std::uint32_t k = 0; k < 3; ++k) {
            std::array<float, 4> v{0, 0, 0, 0};
            if (att->attribute_type() == GA::POSITION)
                std::memcpy(v.data(), tri.data() + 3 * k, 3 * sizeof(float));
            pa->SetAttributeValue(draco::AttributeValueIndex(k), v.data());
        }
    }
    return p;
}

namespace {

// Value `p` of `att` as glTF gets it: texture v flipped as GltfAsset::AddDracoTexture does.
void gltf_value(const draco::PointAttribute& att, std::uint32_t p, float* out) {
    att.GetValue(att.mapped_index(draco::PointIndex(p)), out);
    if (att.attribute_type() == GA::TEX_COORD) out[1] = flip_v(out[1]);
}

}  // namespace

Result<DirectBin> fill_placeholders(json& doc, std::span<const std::uint8_t> bin,
                                    const DirectOutput& out, const std::string& main_name) {
    DirectBin plan;
    plan.size = bin.size();
    if (out.meshes.empty()) return plan;
    auto fail = [&](const std::string& msg) {
        return make_error(ErrorCode::Internal, "glTF writer: " + msg, SourceLocation{main_name});
    };
    if (!doc.contains("meshes") || !doc.contains("accessors") || !doc.contains("bufferViews"))
        return fail("no meshes, accessors or bufferViews for the placeholders");
    json& accessors = doc["accessors"];
    json& views = doc["bufferViews"];
    std::vector<int> view_users(views.size(), 0);
    for (const json& a : accessors)
        if (a.contains("bufferView") && a["bufferView"].get<std::size_t>() < views.size())
            ++view_users[a["bufferView"].get<std::size_t>()];
    // A new region at the end of the BIN for accessor `acc`, which becomes the
    // only user of its bufferView.
    auto region = [&](json& acc, std::uint64_t bytes, BinRegion r) -> Result<std::uint64_t> {
        if (!acc.contains("bufferView")) return fail("a placeholder accessor has no bufferView");
        const std::size_t v = acc["bufferView"].get<std::size_t>();
        if (v >= views.size() || view_users[v] != 1)
            return fail("a placeholder accessor's bufferView is shared");
        // The placeholder's own bytes (with the random mark) are zeroed in the
        // output, which must be the same from run to run.
        const std::uint64_t old_off = get_u64(views[v], "byteOffset");
        const std::uint64_t old_len = get_u64(views[v], "byteLength");
        if (old_off <= bin.size() && old_len <= bin.size() - old_off)
            plan.zeroed.emplace_back(old_off, old_len);
        r.offset = (plan.size + 3) & ~std::uint64_t{3};
        plan.size = r.offset + bytes;
        views[v]["byteOffset"] = r.offset;
        views[v]["byteLength"] = bytes;
        views[v]["buffer"] = 0;
        acc["byteOffset"] = 0;
        plan.regions.push_back(r);
        return r.offset;
    };
    std::vector<bool> done(out.meshes.size(), false);
    std::vector<std::int64_t> pos_accessor(out.meshes.size(), -1);
    for (json& mesh : doc["meshes"]) {
        if (!mesh.contains("primitives")) continue;
        for (json& prim : mesh["primitives"]) {
            if (prim.contains("extensions") || !prim.contains("attributes") ||
                !prim["attributes"].contains("POSITION"))
                continue;
            // Which placeholder: the first position written for it.
            const json& pa = accessors[prim["attributes"]["POSITION"].get<std::size_t>()];
            if (get_u64(pa, "count") != 3 || get_u64(pa, "componentType") != kFloat ||
                !pa.contains("bufferView"))
                continue;
            const json& pv = views[pa["bufferView"].get<std::size_t>()];
            const std::uint64_t off = get_u64(pv, "byteOffset") + get_u64(pa, "byteOffset");
            if (off + 12 > bin.size()) continue;
            std::array<float, 3> first;
            std::memcpy(first.data(), bin.data() + off, sizeof first);
            const auto marked = marked_id(first, out.mark_y, out.mark_z, out.meshes.size());
            if (!marked) continue;
            const std::uint32_t id = *marked;
            const auto pos_index = prim["attributes"]["POSITION"].get<std::int64_t>();
            if (done[id]) {  // another instance of the same primitive: the same accessors
                if (pos_accessor[id] != pos_index)
                    return fail("placeholder " + std::to_string(id) + " written twice");
                continue;
            }
            done[id] = true;
            pos_accessor[id] = pos_index;
            const draco::Mesh& dm = *out.meshes[id];

            if (!prim.contains("indices")) return fail("a placeholder primitive has no indices");
            json& ia = accessors[prim["indices"].get<std::size_t>()];
            std::uint32_t max_index = 0;
            for (draco::FaceIndex f(0); f < dm.num_faces(); ++f)
                for (int k = 0; k < 3; ++k) max_index = std::max(max_index, dm.face(f)[k].value());
            const std::uint64_t ctype = index_component_type(max_index);
            const std::uint64_t csize = component_size(ctype);
            const std::uint64_t corners = 3 * std::uint64_t{dm.num_faces()};
            MESHPOST_TRY(region(ia, corners * csize,
                                BinRegion{0, id, -1, static_cast<std::uint8_t>(csize)}));
            ia["count"] = corners;
            ia["componentType"] = ctype;
            ia.erase("min");
            ia.erase("max");

            for (auto& [name, index] : prim["attributes"].items()) {
                const draco::PointAttribute* att = source_of(dm, name);
                if (att == nullptr) return fail("placeholder attribute " + name + " has no source");
                int att_id = -1;
                for (int a = 0; a < dm.num_attributes(); ++a)
                    if (dm.attribute(a) == att) att_id = a;
                json& acc = accessors[index.get<std::size_t>()];
                const auto comps = static_cast<std::size_t>(att->num_components());
                const std::uint32_t points = dm.num_points();
                MESHPOST_TRY(
                    region(acc, 4 * std::uint64_t{points} * comps, BinRegion{0, id, att_id, 4}));
                acc["count"] = points;
                if (acc.contains("min") || acc.contains("max")) {
                    std::array<float, 4> v{}, lo{}, hi{};
                    for (std::uint32_t p = 0; p < points; ++p) {
                        gltf_value(*att, p, v.data());
                        for (std::size_t c = 0; c < comps; ++c) {
                            lo[c] = p == 0 ? v[c] : std::min(lo[c], v[c]);
                            hi[c] = p == 0 ? v[c] : std::max(hi[c], v[c]);
                        }
                    }
                    acc["min"] = json::array();
                    acc["max"] = json::array();
                    for (std::size_t c = 0; c < comps; ++c) {
                        acc["min"].push_back(static_cast<double>(lo[c]));
                        acc["max"].push_back(static_cast<double>(hi[c]));
                    }
                }
                if (views[acc["bufferView"].get<std::size_t>()].contains("byteStride"))
                    views[acc["bufferView"].get<std::size_t>()]["byteStride"] = 4 * comps;
            }
        }
    }
    for (std::size_t id = 0; id < done.size(); ++id)
        if (!done[id])
            return fail("mesh " + std::to_string(id) + " was not written by GltfEncoder");
    plan.size = (plan.size + 3) & ~std::uint64_t{3};
    if (!doc.contains("buffers") || !doc["buffers"].is_array() || doc["buffers"].empty())
        return fail("no buffer for the mesh data");
    doc["buffers"][0]["byteLength"] = plan.size;
    return plan;
}

void write_direct_bin(const DirectBin& plan, std::span<const std::uint8_t> bin,
                      const DirectOutput& out, std::uint8_t* dst) {
    if (!bin.empty()) std::memcpy(dst, bin.data(), bin.size());
    for (const auto& [offset, length] : plan.zeroed)
        std::memset(dst + offset, 0, static_cast<std::size_t>(length));
    for (const BinRegion& r : plan.regions) {
        const draco::Mesh& dm = *out.meshes[r.mesh];
        std::uint8_t* const at = dst + r.offset;
        if (r.attribute < 0) {
            const std::uint64_t csize = r.size;
            std::uint64_t k = 0;
            for (draco::FaceIndex f(0); f < dm.num_faces(); ++f)
                for (int c = 0; c < 3; ++c, ++k) {
                    const std::uint32_t v = dm.face(f)[c].value();
                    if (csize == 1) {
                        at[k] = static_cast<std::uint8_t>(v);
                    } else if (csize == 2) {
                        const auto s = static_cast<std::uint16_t>(v);
                        std::memcpy(at + 2 * k, &s, 2);
                    } else {
                        std::memcpy(at + 4 * k, &v, 4);
                    }
                }
            continue;
        }
        const draco::PointAttribute& att = *dm.attribute(r.attribute);
        const auto comps = static_cast<std::size_t>(att.num_components());
        const std::uint32_t points = dm.num_points();
        if (att.is_mapping_identity() && att.size() >= points &&
            att.byte_stride() == static_cast<std::int64_t>(4 * comps)) {
            std::memcpy(at, att.GetAddress(draco::AttributeValueIndex(0)),
                        4 * std::size_t{points} * comps);
            if (att.attribute_type() == GA::TEX_COORD)
                for (std::uint32_t p = 0; p < points; ++p) {
                    float v;
                    std::memcpy(&v, at + 8 * std::size_t{p} + 4, 4);
                    v = flip_v(v);
                    std::memcpy(at + 8 * std::size_t{p} + 4, &v, 4);
                }
        } else {
            std::array<float, 4> v{};
            for (std::uint32_t p = 0; p < points; ++p) {
                gltf_value(att, p, v.data());
                std::memcpy(at + 4 * comps * std::size_t{p}, v.data(), 4 * comps);
            }
        }
    }
}

}  // namespace meshpost::detail
