// SPDX-License-Identifier: Apache-2.0
// glTF 2.0 / GLB input (plain and KHR_draco_mesh_compression) through Draco's
// glTF support (draco::ReadSceneFromFile -> GltfDecoder, scene API; tinygltf
// inside). GltfDecoder itself is not used here: its inline destructor would be
// compiled against the system tiny_gltf.h, whose layout differs from the copy
// built into libdraco (double free on textured files), and its buffer entry
// point reads GLB only; so the checked, self-contained GLB goes through a
// private temporary file. The only TUs
// that see Eigen are this one and gltf_writer.cpp (draco/scene/* need it).
//
// Before Draco sees the file, a checking pass over the JSON (nlohmann) does what
// Draco does not: JSON depth limit (G3), buffer/bufferView/accessor ranges (G4,
// G5), external URIs restricted to plain relative paths under the input's
// directory and inlined as data: URIs (G8), node children range, two parents and
// cycles (G10), and Loss reports for what the scene model cannot carry
// (animations, skins, cameras, morph targets, unknown extensions). Morph targets
// are removed there, because Draco refuses them.
#include <draco/compression/decode.h>
#include <draco/core/decoder_buffer.h>
#include <draco/io/scene_io.h>
#include <draco/material/material.h>
#include <draco/mesh/mesh.h>
#include <draco/scene/scene.h>
#include <draco/texture/texture.h>
#include <draco/texture/texture_map.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cctype>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <string>
#include <tuple>

#include "core/atomic_file.h"
#include "core/result_guard.h"
#include "io/draco/draco_convert.h"
#include "io/draco/drc_header.h"
#include "io/formats.h"
#include "io/gltf/glb.h"
#include "io/gltf/gltf_direct.h"
#include "io/gltf/gltf_json.h"
#include "io/gltf/gltf_uri.h"
#include "io/sandbox/decode_guard.h"

namespace meshpost::detail {
namespace {

using json = nlohmann::json;

std::string num(std::uint64_t v) { return std::to_string(v); }

struct DepthExceeded {};

constexpr std::size_t kMaxJsonDepth = 128;

Result<json> parse_json(std::string_view text, std::uint64_t offset, const ReadContext& ctx) {
    try {
        const json::parser_callback_t cb = [](int depth, json::parse_event_t, json&) {
            if (static_cast<std::size_t>(depth) > kMaxJsonDepth) throw DepthExceeded{};
            return true;
        };
        return json::parse(text.begin(), text.end(), cb, true);
    } catch (const DepthExceeded&) {
        return make_error(ErrorCode::LimitExceeded,
                          "glTF JSON nests deeper than " + num(kMaxJsonDepth) + " levels",
                          ctx.at_byte(offset));
    } catch (const json::parse_error& e) {
        return make_error(ErrorCode::Parse, std::string("glTF JSON: ") + e.what(),
                          ctx.at_byte(offset + e.byte));
    }
}

const char kB64[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";

std::string base64(std::span<const std::uint8_t> in) {
    std::string out;
    out.reserve((in.size() + 2) / 3 * 4);
    std::size_t i = 0;
    for (; i + 2 < in.size(); i += 3) {
        const std::uint32_t v = (in[i] << 16) | (in[i + 1] << 8) | in[i + 2];
        for (int k = 3; k >= 0; --k) out += kB64[(v >> (6 * k)) & 63];
    }
    if (i + 1 == in.size()) {
        const std::uint32_t v = in[i] << 16;
        out += kB64[(v >> 18) & 63];
        out += kB64[(v >> 12) & 63];
        out += "==";
    } else if (i + 2 == in.size()) {
        const std::uint32_t v = (in[i] << 16) | (in[i + 1] << 8);
        out += kB64[(v >> 18) & 63];
        out += kB64[(v >> 12) & 63];
        out += kB64[(v >> 6) & 63];
        out += '=';
    }
    return out;
}

// The payload of a base64 data: URI; nullopt if it is not one or is malformed.
std::optional<std::vector<std::uint8_t>> decode_data_uri(const std::string& uri) {
    const auto comma = uri.find(',');
    if (comma == std::string::npos || uri.rfind(";base64", comma) == std::string::npos)
        return std::nullopt;
    std::vector<std::uint8_t> out;
    out.reserve((uri.size() - comma) / 4 * 3);
    std::uint32_t acc = 0;
    int bits = 0;
    for (std::size_t i = comma + 1; i < uri.size(); ++i) {
        const char c = uri[i];
        if (c == '=') break;
        const char* p = std::strchr(kB64, c);
        if (p == nullptr || c == 0) return std::nullopt;
        acc = (acc << 6) | static_cast<std::uint32_t>(p - kB64);
        bits += 6;
        if (bits >= 8) {
            bits -= 8;
            out.push_back(static_cast<std::uint8_t>((acc >> bits) & 0xffu));
        }
    }
    return out;
}

using gltf::component_size;
using gltf::get_u64;
using gltf::type_components;

const std::set<std::string>& carried_extensions() {
    static const std::set<std::string> k = {"KHR_draco_mesh_compression", "KHR_texture_transform",
                                            "KHR_mesh_quantization"};
    return k;
}

struct Prescanned {
    std::vector<std::uint8_t> bytes;  ///< what Draco decodes (rewritten if needed)
    bool rewritten = false;
    std::vector<std::string> image_uris;                ///< original image URIs, by image index
    std::vector<std::vector<std::uint8_t>> image_data;  ///< encoded image bytes, by image index
    std::vector<std::string> image_mime;
    json doc;
    DirectGeometry direct;  ///< plain primitives, read without Draco
    std::string carried;    ///< skins and animations for the glTF writer (carry_skins_...)
    /// Position grids of the KHR_draco_mesh_compression payloads, by position_fingerprint.
    std::multimap<std::uint64_t, Quantization> grids;
    /// The custom ("_") attributes of plain primitives, in name order (as Draco's
    /// decoder adds them, unnamed), by plain_position_fingerprint.
    struct Custom {
        std::string name;
        bool integer = false;  ///< an integer id (never blended)
    };
    std::multimap<std::uint64_t, std::vector<Custom>> custom;
    /// Morph targets of a KHR_draco_mesh_compression primitive (issue #21): the
    /// payload's decoded positions and each target attribute's deltas, point by point
    /// (the target accessors follow the payload's point order), by position_fingerprint.
    struct Morph {
        std::vector<std::uint32_t> positions;  ///< float bit patterns, 3 per point, -0 as +0
        std::vector<std::string> names;  ///< "TARGET_<t>_POSITION" ... (AttributeKind::MorphDelta)
        std::vector<std::vector<float>> deltas;  ///< per name, 3 per point
        std::string extras;  ///< the shape's extras_json: {"meshpost_gltf_morph": {weights}}
        friend bool operator==(const Morph&, const Morph&) = default;
    };
    std::multimap<std::uint64_t, Morph> morphs;
};

// position_set_fingerprint (gltf_direct.h) of a decoded Draco mesh.
std::uint64_t position_fingerprint(const draco::Mesh& dm) {
    const draco::PointAttribute* pos = dm.GetNamedAttribute(draco::GeometryAttribute::POSITION);
    std::vector<std::array<std::uint32_t, 3>> points;
    if (pos != nullptr && pos->data_type() == draco::DT_FLOAT32 && pos->num_components() == 3) {
        points.resize(dm.num_points());
        for (draco::PointIndex p(0); p < dm.num_points(); ++p)
            std::memcpy(points[p.value()].data(), pos->GetAddress(pos->mapped_index(p)),
                        sizeof(points[0]));
    }
    return position_set_fingerprint(std::move(points), dm.num_faces());
}

// Skins and animations, carried to glTF output through Scene::extras_json as
// {"meshpost_gltf_carry": {skins, animations, accessors, bufferViews, data, node_skins,
// nodes}}: the accessors they use (inverseBindMatrices, sampler input and output), each
// copied tightly into `data` (base64), with indices renumbered. Node indices are the
// input's here; convert_scene renumbers them to the scene's (renumber_carried_nodes).
// Channels that animate morph weights stay when the node's mesh keeps its targets
// (`morph_nodes`), else they go; `lost` counts them.
// Accessors are as the checking pass validated them (in range).
json carry_skins_and_animations(const json& j,
                                const std::vector<std::vector<std::uint8_t>>& buffers,
                                const std::set<std::uint64_t>& morph_nodes,
                                std::size_t& lost_channels, bool& sparse) {
    json carry = json::object();
    const bool has_skins = j.contains("skins") && j["skins"].is_array() && !j["skins"].empty();
    const bool has_anims =
        j.contains("animations") && j["animations"].is_array() && !j["animations"].empty();
    if (!has_skins && !has_anims) return carry;
    std::vector<std::uint8_t> data;
    json accessors = json::array(), views = json::array();
    std::map<std::uint64_t, std::size_t> renumbered;
    auto copy_accessor = [&](const json& index) -> json {
        if (!index.is_number_unsigned()) return index;
        const std::uint64_t a = index.get<std::uint64_t>();
        if (const auto it = renumbered.find(a); it != renumbered.end()) return it->second;
        json acc = j["accessors"][a];
        if (acc.contains("sparse")) sparse = true;
        acc.erase("sparse");
        if (acc.contains("bufferView")) {
            const json& bv = j["bufferViews"][acc["bufferView"].get<std::size_t>()];
            const std::uint64_t elem = component_size(get_u64(acc, "componentType")) *
                                       type_components(acc["type"].get<std::string>());
            const std::uint64_t stride = std::max(get_u64(bv, "byteStride"), elem);
            const std::uint64_t count = get_u64(acc, "count");
            const std::uint64_t base = get_u64(bv, "byteOffset") + get_u64(acc, "byteOffset");
            const std::uint64_t b = get_u64(bv, "buffer");
            if (b >= buffers.size() || base + (count - 1) * stride + elem > buffers[b].size()) {
                acc.erase("bufferView");  // not readable here: zeros, as glTF defines
                acc.erase("byteOffset");
                renumbered[a] = accessors.size();
                accessors.push_back(std::move(acc));
                return renumbered[a];
            }
            const auto& buf = buffers[b];
            while (data.size() % 4 != 0) data.push_back(0);
            json view = {{"buffer", 0}, {"byteOffset", data.size()}, {"byteLength", count * elem}};
            for (std::uint64_t i = 0; i < count; ++i) {
                const auto* src = buf.data() + base + i * stride;
                data.insert(data.end(), src, src + elem);
            }
            acc["bufferView"] = views.size();
            acc.erase("byteOffset");
            views.push_back(std::move(view));
        }
        renumbered[a] = accessors.size();
        accessors.push_back(std::move(acc));
        return renumbered[a];
    };
    json skins = has_skins ? j["skins"] : json::array();
    for (json& sk : skins)
        if (sk.is_object() && sk.contains("inverseBindMatrices"))
            sk["inverseBindMatrices"] = copy_accessor(sk["inverseBindMatrices"]);
    json anims = json::array();
    if (has_anims)
        for (const json& an : j["animations"]) {
            if (!an.is_object() || !an.contains("channels") || !an.contains("samplers")) continue;
            json out = an;
            out["channels"] = json::array();
            std::map<std::uint64_t, std::size_t> sampler_of;
            out["samplers"] = json::array();
            for (const json& ch : an["channels"]) {
                if (ch.contains("target") &&
                    ch["target"].value("path", std::string()) == "weights" &&
                    !morph_nodes.contains(get_u64(ch["target"], "node", ~0ull))) {
                    ++lost_channels;
                    continue;
                }
                const std::uint64_t si = get_u64(ch, "sampler", ~0ull);
                if (si >= an["samplers"].size()) continue;
                if (!sampler_of.count(si)) {
                    json sm = an["samplers"][si];
                    sm["input"] = copy_accessor(sm["input"]);
                    sm["output"] = copy_accessor(sm["output"]);
                    sampler_of[si] = out["samplers"].size();
                    out["samplers"].push_back(std::move(sm));
                }
                json c = ch;
                c["sampler"] = sampler_of[si];
                out["channels"].push_back(std::move(c));
            }
            if (!out["channels"].empty()) anims.push_back(std::move(out));
        }
    json node_skins = json::object();
    if (j.contains("nodes") && j["nodes"].is_array())
        for (std::size_t n = 0; n < j["nodes"].size(); ++n) {
            const json& node = j["nodes"][n];
            if (node.is_object() && node.contains("skin")) node_skins[num(n)] = node["skin"];
        }
    json c = {{"accessors", std::move(accessors)},
              {"bufferViews", std::move(views)},
              {"data", base64(data)},
              {"node_skins", std::move(node_skins)}};
    if (!skins.empty()) c["skins"] = std::move(skins);
    if (!anims.empty()) c["animations"] = std::move(anims);
    carry["meshpost_gltf_carry"] = std::move(c);
    return carry;
}

// Morph target deltas of a decoded primitive as MorphDelta channels of `mesh`: each
// vertex takes the deltas of the payload points at its position. False (and `mesh`
// unchanged) when a vertex has no such point or points at one position disagree.
bool attach_morph_targets(Mesh& mesh, const Prescanned::Morph& morph) {
    std::map<std::array<std::uint32_t, 3>, std::uint32_t> point_at;
    const std::size_t points = morph.positions.size() / 3;
    auto same_deltas = [&](std::size_t a, std::size_t b) {
        for (const std::vector<float>& d : morph.deltas)
            for (std::size_t k = 0; k < 3; ++k)  // bit patterns: -0 and NaN as they are
                if (std::bit_cast<std::uint32_t>(d[3 * a + k]) !=
                    std::bit_cast<std::uint32_t>(d[3 * b + k]))
                    return false;
        return true;
    };
    for (std::size_t i = 0; i < points; ++i) {
        const std::array<std::uint32_t, 3> key = {
            morph.positions[3 * i], morph.positions[3 * i + 1], morph.positions[3 * i + 2]};
        const auto [it, fresh] = point_at.emplace(key, static_cast<std::uint32_t>(i));
        if (!fresh && !same_deltas(it->second, i)) return false;
    }
    std::vector<AttributeChannel> channels(morph.names.size());
    for (std::size_t c = 0; c < channels.size(); ++c) {
        channels[c].name = morph.names[c];
        channels[c].kind = AttributeKind::MorphDelta;
        channels[c].binding = Binding::PerVertex;
        channels[c].components = 3;
        channels[c].values.resize(3 * mesh.vertex_count());
    }
    for (std::size_t v = 0; v < mesh.vertex_count(); ++v) {
        std::array<std::uint32_t, 3> key{};
        std::memcpy(key.data(), &mesh.positions[v], 12);
        for (std::uint32_t& b : key)
            if (b == 0x80000000u) b = 0;
        const auto it = point_at.find(key);
        if (it == point_at.end()) return false;
        for (std::size_t c = 0; c < channels.size(); ++c)
            std::memcpy(channels[c].values.data() + 3 * v,
                        morph.deltas[c].data() + 3 * std::size_t(it->second), 12);
    }
    for (AttributeChannel& ch : channels) mesh.attributes.push_back(std::move(ch));
    return true;
}

// The checking pass; see the file comment.
Result<Prescanned> prescan(std::span<const std::uint8_t> bytes, const ReadContext& ctx) {
    Prescanned out;
    const bool is_glb = bytes.size() >= 4 && std::memcmp(bytes.data(), "glTF", 4) == 0;
    GlbParts glb;
    std::string_view text(reinterpret_cast<const char*>(bytes.data()), bytes.size());
    std::uint64_t json_offset = 0;
    if (is_glb) {
        MESHPOST_ASSIGN_OR_RETURN(glb, parse_glb(bytes, ctx));
        text = glb.json;
        json_offset = glb.json_offset;
    }
    MESHPOST_ASSIGN_OR_RETURN(out.doc, parse_json(text, json_offset, ctx));
    json& j = out.doc;
    auto perr = [&](const std::string& pointer, const std::string& msg,
                    ErrorCode code = ErrorCode::Parse) {
        return make_error(code, pointer + ": " + msg, ctx.at());
    };
    if (!j.is_object()) return perr("/", "glTF JSON is not an object");
    const auto asset = j.find("asset");
    if (asset == j.end() || !asset->is_object() || !asset->contains("version") ||
        !(*asset)["version"].is_string())
        return perr("/asset/version", "missing (not a glTF 2.0 file?)");
    const std::string version = (*asset)["version"].get<std::string>();
    if (!version.starts_with("2."))
        return perr("/asset/version", "glTF version " + version + " is not supported (2.x only)",
                    ErrorCode::Unsupported);
    bool rewritten = false;

    // What cannot be carried.
    // Cameras ride on their nodes' extras_json (node_extras), skins and animations on
    // the scene's (carry_skins_and_animations), to glTF output.
    // Writers of other formats report them as lost (gltf_only_content).
    if (j.contains("extensionsUsed") && j["extensionsUsed"].is_array()) {
        std::string lost, material_only;
        for (const auto& e : j["extensionsUsed"]) {
            if (!e.is_string() || carried_extensions().count(e.get<std::string>())) continue;
            const std::string name = e.get<std::string>();
            // Material extensions ride with the material (carry_material) to glTF output.
            std::string& list =
                name.starts_with("KHR_materials_") && name != "KHR_materials_variants"
                    ? material_only
                    : lost;
            list += (list.empty() ? "" : ", ") + name;
        }
        if (!lost.empty())
            ctx.report(Diagnostic::Kind::Loss, "glTF extensions not carried: " + lost);
        if (!material_only.empty())
            ctx.report(Diagnostic::Kind::Loss,
                       "glTF material extensions kept in glTF/GLB output only (other formats "
                       "drop them): " +
                           material_only);
    }
    if (j.contains("extensionsRequired") && j["extensionsRequired"].is_array()) {
        for (const auto& e : j["extensionsRequired"])
            if (!e.is_string() || !carried_extensions().count(e.get<std::string>()))
                return perr("/extensionsRequired",
                            "required extension " +
                                (e.is_string() ? e.get<std::string>() : e.dump()) +
                                " is not supported",
                            ErrorCode::Unsupported);
    }

    // Buffers: lengths available, external files inlined.
    std::vector<std::uint64_t> buffer_len;
    std::vector<std::vector<std::uint8_t>> buffer_data;  // bytes of each buffer, for index checks
    if (j.contains("buffers") && j["buffers"].is_array()) {
        auto& buffers = j["buffers"];
        for (std::size_t i = 0; i < buffers.size(); ++i) {
            json& b = buffers[i];
            const std::string ptr = "/buffers/" + num(i);
            if (!b.is_object()) return perr(ptr, "not an object");
            const std::uint64_t declared = get_u64(b, "byteLength");
            std::uint64_t have = 0;
            if (!b.contains("uri")) {
                if (!(is_glb && i == 0 && glb.has_bin))
                    return perr(ptr, "has no uri and there is no GLB BIN chunk for it");
                have = glb.bin.size();
                buffer_data.emplace_back(glb.bin.begin(), glb.bin.end());
            } else if (!b["uri"].is_string()) {
                return perr(ptr + "/uri", "not a string");
            } else {
                const std::string uri = b["uri"].get<std::string>();
                if (uri.starts_with("data:")) {
                    auto data = decode_data_uri(uri);
                    if (!data) return perr(ptr + "/uri", "data: URI is not valid base64");
                    have = data->size();
                    buffer_data.push_back(std::move(*data));
                } else {
                    const std::string rel = percent_decode(uri);
                    if (!is_safe_relative(rel))
                        return perr(ptr + "/uri",
                                    "external URI '" + uri +
                                        "' is not a plain relative path under the input's "
                                        "directory (no scheme, absolute path or '..')");
                    if (ctx.base_dir.empty())
                        return perr(ptr + "/uri",
                                    "external buffer file '" + uri +
                                        "' cannot be resolved: the input was read from memory");
                    const std::filesystem::path file = ctx.base_dir / rel;
                    std::error_code ec;
                    if (!std::filesystem::is_regular_file(file, ec))
                        return perr(ptr + "/uri", "missing buffer file '" + file.string() + "'",
                                    ErrorCode::Io);
                    const std::uint64_t max =
                        ctx.options ? ctx.options->limits.max_input_bytes : (1ull << 30);
                    MESHPOST_ASSIGN_OR_RETURN(const auto data, read_file(file, max));
                    have = data.size();
                    b["uri"] = "data:application/octet-stream;base64," + base64(data);
                    buffer_data.push_back(data);
                    rewritten = true;
                }
            }
            if (have < declared)
                return perr(ptr, "BUFFER_BYTE_LENGTH_MISMATCH: byteLength is " + num(declared) +
                                     " but the data has " + num(have) + " bytes");
            buffer_len.push_back(declared);
        }
    }
    // Images: external files inlined likewise.
    if (j.contains("images") && j["images"].is_array()) {
        auto& images = j["images"];
        for (std::size_t i = 0; i < images.size(); ++i) {
            json& im = images[i];
            std::string uri;
            if (im.is_object() && im.contains("uri") && im["uri"].is_string())
                uri = im["uri"].get<std::string>();
            out.image_uris.push_back(uri.starts_with("data:") ? std::string() : uri);
            out.image_data.emplace_back();
            out.image_mime.push_back(im.is_object() ? im.value("mimeType", std::string())
                                                    : std::string());
            if (uri.starts_with("data:")) {
                auto data = decode_data_uri(uri);
                if (data) out.image_data.back() = std::move(*data);
                const auto semi = uri.find(';');
                if (out.image_mime.back().empty() && semi != std::string::npos && semi > 5)
                    out.image_mime.back() = uri.substr(5, semi - 5);
            }
            if (uri.empty() || uri.starts_with("data:")) continue;
            const std::string ptr = "/images/" + num(i) + "/uri";
            const std::string rel = percent_decode(uri);
            if (!is_safe_relative(rel))
                return perr(ptr, "external URI '" + uri +
                                     "' is not a plain relative path under the input's directory");
            if (ctx.base_dir.empty())
                return perr(ptr, "external image '" + uri +
                                     "' cannot be resolved: the input was read from memory");
            const std::filesystem::path file = ctx.base_dir / rel;
            std::error_code ec;
            if (!std::filesystem::is_regular_file(file, ec))
                return perr(ptr, "missing image file '" + file.string() + "'", ErrorCode::Io);
            const std::uint64_t max =
                ctx.options ? ctx.options->limits.max_input_bytes : (1ull << 30);
            MESHPOST_ASSIGN_OR_RETURN(const auto data, read_file(file, max));
            std::string mime = im.value("mimeType", std::string());
            if (mime.empty()) {
                std::string ext = std::filesystem::path(rel).extension().string();
                for (char& c : ext)
                    c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
                mime = ext == ".png"                       ? "image/png"
                       : (ext == ".jpg" || ext == ".jpeg") ? "image/jpeg"
                                                           : "application/octet-stream";
            }
            im["uri"] = "data:" + mime + ";base64," + base64(data);
            out.image_data.back() = data;
            out.image_mime.back() = mime;
            rewritten = true;
        }
    }
    // bufferViews and accessors in range (checked 64-bit arithmetic; values < 2^53).
    std::vector<std::uint64_t> view_len;
    if (j.contains("bufferViews") && j["bufferViews"].is_array()) {
        const auto& views = j["bufferViews"];
        for (std::size_t i = 0; i < views.size(); ++i) {
            const std::string ptr = "/bufferViews/" + num(i);
            const json& v = views[i];
            if (!v.is_object()) return perr(ptr, "not an object");
            const std::uint64_t buf = get_u64(v, "buffer", ~0ull);
            if (buf >= buffer_len.size()) return perr(ptr + "/buffer", "buffer index out of range");
            const std::uint64_t off = get_u64(v, "byteOffset"), len = get_u64(v, "byteLength");
            if (off > buffer_len[buf] || len > buffer_len[buf] - off)
                return perr(ptr, "BUFFER_VIEW_TOO_LONG: bytes " + num(off) + "+" + num(len) +
                                     " exceed buffer " + num(buf) + " of " + num(buffer_len[buf]) +
                                     " bytes");
            view_len.push_back(len);
        }
    }
    if (j.contains("accessors") && j["accessors"].is_array()) {
        const auto& accessors = j["accessors"];
        const Limits lim = ctx.options ? ctx.options->limits : Limits{};
        for (std::size_t i = 0; i < accessors.size(); ++i) {
            const std::string ptr = "/accessors/" + num(i);
            const json& a = accessors[i];
            if (!a.is_object()) return perr(ptr, "not an object");
            const std::uint64_t count = get_u64(a, "count");
            if (count > 3 * std::max(lim.max_faces, lim.max_vertices))
                return perr(
                    ptr + "/count",
                    "count " + num(count) + " is over the limits (--max-faces/--max-vertices)",
                    ErrorCode::LimitExceeded);
            if (!a.contains("type") || !a["type"].is_string() || !a.contains("componentType"))
                return perr(ptr, "type and componentType are required");
            const std::uint64_t elem = component_size(get_u64(a, "componentType")) *
                                       type_components(a["type"].get<std::string>());
            if (elem == 0) return perr(ptr, "unknown componentType or type");
            if (count == 0) return perr(ptr + "/count", "must be at least 1");
            if (!a.contains("bufferView")) continue;  // zeros, or Draco-compressed
            const std::uint64_t view = get_u64(a, "bufferView", ~0ull);
            if (view >= view_len.size())
                return perr(ptr + "/bufferView", "bufferView index out of range");
            const auto& bv = j["bufferViews"][view];
            const std::uint64_t stride = std::max(get_u64(bv, "byteStride"), elem);
            const std::uint64_t off = get_u64(a, "byteOffset");
            if (count == 0) continue;
            // Without overflow: offsets and strides from the file can be up to 2^64 - 1.
            const std::uint64_t have = view_len[view];
            if (elem > have || off > have - elem || (have - elem - off) / stride < count - 1)
                return perr(ptr, "ACCESSOR_TOO_LONG: byteOffset " + num(off) + " + " +
                                     num(count - 1) + " x stride " + num(stride) + " + " +
                                     num(elem) + " bytes exceed bufferView " + num(view) +
                                     ", which has " + num(have));
        }
    }
    // Images stored in bufferViews (GLB).
    for (std::size_t i = 0; i < out.image_data.size(); ++i) {
        const json& im = j["images"][i];
        if (!out.image_data[i].empty() || !im.is_object() || !im.contains("bufferView")) continue;
        const std::uint64_t view = get_u64(im, "bufferView", ~0ull);
        if (view >= view_len.size())
            return perr("/images/" + num(i) + "/bufferView", "bufferView index out of range");
        const json& bv = j["bufferViews"][view];
        const std::uint64_t buf = get_u64(bv, "buffer"), off = get_u64(bv, "byteOffset");
        if (buf < buffer_data.size() && off + view_len[view] <= buffer_data[buf].size())
            out.image_data[i].assign(
                buffer_data[buf].begin() + static_cast<std::ptrdiff_t>(off),
                buffer_data[buf].begin() + static_cast<std::ptrdiff_t>(off + view_len[view]));
    }
    // Primitives (not Draco-compressed): attribute counts agree, indices < vertex count (G6).
    if (j.contains("meshes") && j["meshes"].is_array() && j.contains("accessors")) {
        const auto& accessors = j["accessors"];
        auto accessor = [&](const json& v, const std::string& ptr) -> Result<const json*> {
            if (!v.is_number_unsigned() || v.get<std::uint64_t>() >= accessors.size())
                return perr(ptr, "accessor index out of range");
            return &accessors[v.get<std::size_t>()];
        };
        const auto& meshes = j["meshes"];
        // Names Draco's decoder (and so the direct path) skips without a word.
        std::set<std::string> skipped;
        for (std::size_t m = 0; m < meshes.size(); ++m) {
            if (!meshes[m].is_object() || !meshes[m].contains("primitives")) continue;
            const auto& prims = meshes[m]["primitives"];
            for (std::size_t p = 0; p < prims.size(); ++p) {
                const json& prim = prims[p];
                const std::string ptr = "/meshes/" + num(m) + "/primitives/" + num(p);
                if (!prim.is_object() || !prim.contains("attributes") ||
                    !prim["attributes"].is_object())
                    continue;
                for (const auto& [name, index] : prim["attributes"].items()) {
                    static const std::set<std::string> kRead = {
                        "POSITION", "NORMAL",  "TEXCOORD_0", "TEXCOORD_1",
                        "TANGENT",  "COLOR_0", "JOINTS_0",   "WEIGHTS_0"};
                    if (!kRead.count(name) && !name.starts_with("_")) skipped.insert(name);
                }
                if (prim.contains("extensions") &&
                    prim["extensions"].contains("KHR_draco_mesh_compression"))
                    continue;
                if (!prim["attributes"].contains("POSITION")) continue;
                MESHPOST_ASSIGN_OR_RETURN(const json* pa, accessor(prim["attributes"]["POSITION"],
                                                                   ptr + "/attributes/POSITION"));
                const std::uint64_t n = get_u64(*pa, "count");
                for (const auto& [name, idx] : prim["attributes"].items()) {
                    MESHPOST_ASSIGN_OR_RETURN(const json* a,
                                              accessor(idx, ptr + "/attributes/" + name));
                    if (get_u64(*a, "count") != n)
                        return perr(ptr + "/attributes/" + name,
                                    "MESH_PRIMITIVE_UNEQUAL_ACCESSOR_COUNT: count " +
                                        num(get_u64(*a, "count")) + " but POSITION has " + num(n));
                }
                if (!prim.contains("indices")) continue;
                MESHPOST_ASSIGN_OR_RETURN(const json* ia,
                                          accessor(prim["indices"], ptr + "/indices"));
                if (!ia->contains("bufferView")) continue;
                const std::uint64_t view = get_u64(*ia, "bufferView");
                const json& bv = j["bufferViews"][view];
                const std::uint64_t buf = get_u64(bv, "buffer");
                const std::uint64_t csize = component_size(get_u64(*ia, "componentType"));
                const std::uint64_t ctype = get_u64(*ia, "componentType");
                if (ctype != 5121 && ctype != 5123 && ctype != 5125)
                    return perr(ptr + "/indices", "indices must be unsigned integers");
                const std::uint64_t stride = std::max(get_u64(bv, "byteStride"), csize);
                const std::uint64_t base = get_u64(bv, "byteOffset") + get_u64(*ia, "byteOffset");
                const std::uint64_t count = get_u64(*ia, "count");
                if (buf >= buffer_data.size()) continue;
                const auto& data = buffer_data[buf];
                for (std::uint64_t k = 0; k < count; ++k) {
                    const std::uint64_t at = base + k * stride;
                    if (at + csize > data.size())
                        return perr(ptr + "/indices", "index data past the buffer");
                    std::uint32_t v = 0;
                    if (csize == 1)
                        v = data[at];
                    else if (csize == 2)
                        v = static_cast<std::uint32_t>(data[at] | (data[at + 1] << 8));
                    else
                        std::memcpy(&v, data.data() + at, 4);
                    if (v >= n)
                        return perr(ptr + "/indices",
                                    "ACCESSOR_INDEX_OOB: index " + num(v) + " at position " +
                                        num(k) + " is not below the vertex count " + num(n));
                }
            }
        }
        if (!skipped.empty()) {
            std::string names;
            for (const auto& n : skipped) names += (names.empty() ? "" : ", ") + n;
            ctx.report(Diagnostic::Kind::Loss,
                       "glTF attributes not carried (Draco's glTF decoder reads only POSITION, "
                       "NORMAL, TEXCOORD_0/1, TANGENT, COLOR_0, JOINTS_0, WEIGHTS_0 and _*): " +
                           names);
        }
    }
    // Object references in range (tinygltf and Draco index with them unchecked).
    {
        auto size_of = [&](const char* key) -> std::uint64_t {
            return j.contains(key) && j[key].is_array() ? j[key].size() : 0;
        };
        const std::uint64_t n_nodes = size_of("nodes"), n_meshes = size_of("meshes"),
                            n_accessors = size_of("accessors"), n_views = size_of("bufferViews"),
                            n_materials = size_of("materials"), n_textures = size_of("textures"),
                            n_images = size_of("images"), n_samplers = size_of("samplers"),
                            n_skins = size_of("skins"), n_cameras = size_of("cameras"),
                            n_scenes = size_of("scenes");
        std::string bad;
        auto ref = [&](const json& obj, const char* key, std::uint64_t limit,
                       const std::string& ptr) {
            if (!bad.empty() || !obj.is_object() || !obj.contains(key)) return;
            const json& v = obj[key];
            if (!v.is_number_unsigned() || v.get<std::uint64_t>() >= limit)
                bad = ptr + "/" + key + ": index " + v.dump() + " is out of range (" + num(limit) +
                      " available)";
        };
        auto each = [&](const char* key, auto&& fn) {
            if (!j.contains(key) || !j[key].is_array()) return;
            for (std::size_t i = 0; i < j[key].size(); ++i)
                fn(j[key][i], "/" + std::string(key) + "/" + num(i));
        };
        ref(j, "scene", n_scenes, "");
        each("scenes", [&](const json& sc, const std::string& ptr) {
            if (sc.is_object() && sc.contains("nodes") && sc["nodes"].is_array())
                for (std::size_t k = 0; k < sc["nodes"].size(); ++k)
                    if (bad.empty() && (!sc["nodes"][k].is_number_unsigned() ||
                                        sc["nodes"][k].get<std::uint64_t>() >= n_nodes))
                        bad = ptr + "/nodes/" + num(k) + ": node index out of range";
        });
        each("nodes", [&](const json& n, const std::string& ptr) {
            ref(n, "mesh", n_meshes, ptr);
            ref(n, "skin", n_skins, ptr);
            ref(n, "camera", n_cameras, ptr);
        });
        each("meshes", [&](const json& m, const std::string& ptr) {
            if (!m.is_object() || !m.contains("primitives") || !m["primitives"].is_array() ||
                m["primitives"].empty()) {
                if (bad.empty()) bad = ptr + "/primitives: missing or empty";
                return;
            }
            for (std::size_t k = 0; k < m["primitives"].size(); ++k) {
                const json& p = m["primitives"][k];
                const std::string pp = ptr + "/primitives/" + num(k);
                ref(p, "material", n_materials, pp);
                ref(p, "indices", n_accessors, pp);
                if (p.is_object() && p.contains("attributes") && p["attributes"].is_object())
                    for (const auto& [name, a] : p["attributes"].items())
                        ref(p["attributes"], name.c_str(), n_accessors, pp + "/attributes");
                else if (bad.empty())
                    bad = pp + "/attributes: missing";
                if (p.is_object() && p.contains("extensions") && p["extensions"].is_object() &&
                    p["extensions"].contains("KHR_draco_mesh_compression")) {
                    const json& d = p["extensions"]["KHR_draco_mesh_compression"];
                    ref(d, "bufferView", n_views, pp + "/extensions/KHR_draco_mesh_compression");
                    if (bad.empty() && (!d.is_object() || !d.contains("bufferView")))
                        bad = pp + "/extensions/KHR_draco_mesh_compression: no bufferView";
                    // G11: the extension allows only these two modes.
                    if (bad.empty() && p.contains("mode") &&
                        !(p["mode"].is_number_unsigned() && (p["mode"].get<std::uint64_t>() == 4 ||
                                                             p["mode"].get<std::uint64_t>() == 5)))
                        bad = pp + "/mode: " + p["mode"].dump() +
                              "; a KHR_draco_mesh_compression primitive must be TRIANGLES (4) "
                              "or TRIANGLE_STRIP (5)";
                }
            }
        });
        each("accessors", [&](const json& a, const std::string& ptr) {
            if (a.is_object() && a.contains("sparse") && bad.empty())
                bad = ptr + "/sparse: sparse accessors are not supported";
        });
        each("textures", [&](const json& t, const std::string& ptr) {
            ref(t, "source", n_images, ptr);
            ref(t, "sampler", n_samplers, ptr);
        });
        each("materials", [&](const json& m, const std::string& ptr) {
            if (!m.is_object()) return;
            for (const char* k : {"normalTexture", "occlusionTexture", "emissiveTexture"})
                if (m.contains(k)) ref(m[k], "index", n_textures, ptr + "/" + k);
            if (m.contains("pbrMetallicRoughness") && m["pbrMetallicRoughness"].is_object())
                for (const char* k : {"baseColorTexture", "metallicRoughnessTexture"})
                    if (m["pbrMetallicRoughness"].contains(k))
                        ref(m["pbrMetallicRoughness"][k], "index", n_textures,
                            ptr + "/pbrMetallicRoughness/" + k);
        });
        each("skins", [&](const json& sk, const std::string& ptr) {
            ref(sk, "inverseBindMatrices", n_accessors, ptr);
            ref(sk, "skeleton", n_nodes, ptr);
            if (sk.is_object() && sk.contains("joints") && sk["joints"].is_array())
                for (std::size_t k = 0; k < sk["joints"].size(); ++k)
                    if (bad.empty() && (!sk["joints"][k].is_number_unsigned() ||
                                        sk["joints"][k].get<std::uint64_t>() >= n_nodes))
                        bad = ptr + "/joints/" + num(k) + ": node index out of range";
        });
        each("animations", [&](const json& an, const std::string& ptr) {
            if (!an.is_object()) return;
            const std::uint64_t n_anim_samplers =
                an.contains("samplers") && an["samplers"].is_array() ? an["samplers"].size() : 0;
            if (an.contains("samplers") && an["samplers"].is_array())
                for (std::size_t k = 0; k < an["samplers"].size(); ++k) {
                    ref(an["samplers"][k], "input", n_accessors, ptr + "/samplers/" + num(k));
                    ref(an["samplers"][k], "output", n_accessors, ptr + "/samplers/" + num(k));
                }
            if (an.contains("channels") && an["channels"].is_array())
                for (std::size_t k = 0; k < an["channels"].size(); ++k) {
                    const json& c = an["channels"][k];
                    ref(c, "sampler", n_anim_samplers, ptr + "/channels/" + num(k));
                    if (c.is_object() && c.contains("target"))
                        ref(c["target"], "node", n_nodes, ptr + "/channels/" + num(k) + "/target");
                }
        });
        if (!bad.empty()) return make_error(ErrorCode::Parse, bad, ctx.at());
    }
    // KHR_draco_mesh_compression payloads: decode each once with draco::Decoder and
    // check it against the primitive before tinygltf and Draco's scene decoder use it
    // unchecked: every attribute id must be in the payload (D10; tinygltf crashes
    // otherwise). Accessor counts that differ from the decoded counts (D11) are
    // reported, not fatal: Draco-2017-era files (2CylinderEngine) have them, and the
    // decoded counts are what is used.
    // The payloads are decoded in a child process under the decode budget (D3:
    // Draco 1.5.5 allocates from counts it has not checked); the parent decodes
    // them again only once they are known to fit.
    auto probe = [&](const ReadContext& child) -> Result<std::vector<std::uint8_t>> {
        std::uint64_t count_mismatches = 0;
        std::vector<std::pair<std::uint64_t, Quantization>> grids;
        // Payloads of primitives with morph targets: mesh, primitive, fingerprint and
        // the decoded positions (bit patterns), point by point.
        std::vector<
            std::tuple<std::uint64_t, std::uint64_t, std::uint64_t, std::vector<std::uint32_t>>>
            morph_points;
        if (j.contains("meshes") && j["meshes"].is_array()) {
            const auto& meshes = j["meshes"];
            for (std::size_t m = 0; m < meshes.size(); ++m)
                for (std::size_t k = 0; k < meshes[m]["primitives"].size(); ++k) {
                    const json& p = meshes[m]["primitives"][k];
                    if (!p.contains("extensions") || !p["extensions"].is_object() ||
                        !p["extensions"].contains("KHR_draco_mesh_compression"))
                        continue;
                    const std::string ptr = "/meshes/" + num(m) + "/primitives/" + num(k) +
                                            "/extensions/KHR_draco_mesh_compression";
                    const json& d = p["extensions"]["KHR_draco_mesh_compression"];
                    const json& bv = j["bufferViews"][d["bufferView"].get<std::size_t>()];
                    const std::uint64_t buf = get_u64(bv, "buffer"),
                                        off = get_u64(bv, "byteOffset"),
                                        len = get_u64(bv, "byteLength");
                    if (buf >= buffer_data.size() || off + len > buffer_data[buf].size())
                        return perr(ptr, "Draco bufferView data is missing");
                    const std::span<const std::uint8_t> payload(buffer_data[buf].data() + off,
                                                                static_cast<std::size_t>(len));
                    MESHPOST_TRY(check_draco_header(payload, child));
                    draco::DecoderBuffer db;
                    db.Init(reinterpret_cast<const char*>(payload.data()), payload.size());
                    draco::Decoder decoder;
                    // POSITION decoded as integers and dequantized by dequantize_positions
                    // (bit-identical to a plain decode) so that its grid is known.
                    decoder.SetSkipAttributeTransform(draco::GeometryAttribute::POSITION);
                    auto decoded = decoder.DecodeMeshFromBuffer(&db);
                    if (!decoded.ok())
                        return perr(ptr,
                                    "Draco decode failed: " + decoded.status().error_msg_string());
                    draco::Mesh& dm = *decoded.value();
                    MESHPOST_ASSIGN_OR_RETURN(const Quantization q,
                                              dequantize_positions(dm, child));
                    if (q.is_set()) grids.push_back({position_fingerprint(dm), q});
                    const draco::PointAttribute* pa =
                        dm.GetNamedAttribute(draco::GeometryAttribute::POSITION);
                    if (p.contains("targets") && p["targets"].is_array() && !p["targets"].empty() &&
                        pa != nullptr && pa->data_type() == draco::DT_FLOAT32 &&
                        pa->num_components() == 3) {
                        std::vector<std::uint32_t> bits(3ull * dm.num_points());
                        for (draco::PointIndex pi(0); pi < dm.num_points(); ++pi)
                            std::memcpy(bits.data() + 3ull * pi.value(),
                                        pa->GetAddress(pa->mapped_index(pi)), 12);
                        for (std::uint32_t& b : bits)
                            if (b == 0x80000000u) b = 0;  // -0 as +0
                        morph_points.emplace_back(m, k, position_fingerprint(dm), std::move(bits));
                    }
                    // D4: Draco's sequential decoder does not check face indices.
                    for (std::uint32_t f = 0; f < dm.num_faces(); ++f)
                        for (int c = 0; c < 3; ++c)
                            if (dm.face(draco::FaceIndex(f))[c].value() >= dm.num_points())
                                return perr(ptr, "DRACO_INDEX_RANGE: face " + num(f) +
                                                     " uses point " +
                                                     num(dm.face(draco::FaceIndex(f))[c].value()) +
                                                     " of " + num(dm.num_points()));
                    if (p.contains("indices")) {
                        const std::uint64_t count =
                            get_u64(j["accessors"][p["indices"].get<std::size_t>()], "count");
                        if (count != 3ull * dm.num_faces()) ++count_mismatches;
                    }
                    if (!d.contains("attributes") || !d["attributes"].is_object())
                        return perr(ptr + "/attributes", "missing");
                    for (const auto& [name, id] : d["attributes"].items()) {
                        if (!id.is_number_unsigned() ||
                            dm.GetAttributeByUniqueId(id.get<std::uint32_t>()) == nullptr)
                            return perr(
                                ptr + "/attributes/" + name,
                                "attribute id " + id.dump() + " is not in the Draco payload");
                        if (!p["attributes"].contains(name))
                            return perr(ptr + "/attributes/" + name,
                                        "not among the primitive's attributes");
                        const std::size_t acc = p["attributes"][name].get<std::size_t>();
                        const std::uint64_t count = get_u64(j["accessors"][acc], "count");
                        if (count != dm.num_points()) ++count_mismatches;
                        // D5: the accessor's type must match the decoded component count.
                        const int have =
                            dm.GetAttributeByUniqueId(id.get<std::uint32_t>())->num_components();
                        const json& a = j["accessors"][acc];
                        const json type = a.contains("type") ? a["type"] : json();
                        const std::uint64_t want =
                            type.is_string() ? type_components(type.get<std::string>()) : 0;
                        if (have <= 0 || want != static_cast<std::uint64_t>(have))
                            return perr(ptr + "/attributes/" + name,
                                        "the Draco attribute with unique id " + id.dump() +
                                            " has " + std::to_string(have) +
                                            " components, but /accessors/" + num(acc) +
                                            " has type " + type.dump());
                    }
                }
        }
        ByteWriter w;
        w.u64(count_mismatches);
        w.u64(grids.size());
        for (const auto& [fingerprint, q] : grids) {
            w.u64(fingerprint);
            w.f64(q.step);
            for (const double o : q.origin) w.f64(o);
            w.f64(q.range);
            w.u8(q.bits);
        }
        w.u64(morph_points.size());
        for (const auto& [m, k, fingerprint, bits] : morph_points) {
            w.u64(m);
            w.u64(k);
            w.u64(fingerprint);
            w.vec(bits);
        }
        return std::move(w.bytes());
    };
    bool has_draco_payload = false;
    if (j.contains("meshes") && j["meshes"].is_array())
        for (const json& m : j["meshes"])
            if (m.is_object() && m.contains("primitives") && m["primitives"].is_array())
                for (const json& p : m["primitives"])
                    has_draco_payload =
                        has_draco_payload ||
                        (p.is_object() && p.contains("extensions") && p["extensions"].is_object() &&
                         p["extensions"].contains("KHR_draco_mesh_compression"));
    std::uint64_t count_mismatches = 0;
    struct MorphPoints {
        std::uint64_t mesh = 0, primitive = 0, fingerprint = 0;
        std::vector<std::uint32_t> bits;
    };
    std::vector<MorphPoints> morph_points;
    if (has_draco_payload) {
        MESHPOST_ASSIGN_OR_RETURN(const std::vector<std::uint8_t> probed,
                                  run_guarded(probe, ctx, "Draco"));
        ByteReader r(probed);
        std::uint64_t n_grids = 0;
        bool ok = r.u64(count_mismatches) && r.u64(n_grids) && n_grids <= probed.size();
        for (std::uint64_t g = 0; ok && g < n_grids; ++g) {
            std::uint64_t fingerprint = 0;
            Quantization q;
            ok = r.u64(fingerprint) && r.f64(q.step) && r.f64(q.origin[0]) && r.f64(q.origin[1]) &&
                 r.f64(q.origin[2]) && r.f64(q.range) && r.u8(q.bits);
            q.has_grid = true;
            out.grids.emplace(fingerprint, q);
        }
        std::uint64_t n_morph = 0;
        ok = ok && r.u64(n_morph) && n_morph <= probed.size();
        for (std::uint64_t g = 0; ok && g < n_morph; ++g) {
            MorphPoints mp;
            ok = r.u64(mp.mesh) && r.u64(mp.primitive) && r.u64(mp.fingerprint) && r.vec(mp.bits);
            morph_points.push_back(std::move(mp));
        }
        if (!ok || !r.at_end())
            return make_error(ErrorCode::Internal, "malformed result from the Draco probe",
                              ctx.at());
    }
    if (count_mismatches > 0)
        ctx.report(Diagnostic::Kind::Note,
                   num(count_mismatches) +
                       " KHR_draco_mesh_compression accessor counts differ from the decoded "
                       "Draco data (spec: must match); the decoded data is used");
    // Morph targets (issue #21): Draco refuses them, so they leave the document Draco
    // sees. Those of meshes whose primitives are all Draco payloads with dense float
    // POSITION/NORMAL/TANGENT target accessors are kept (Prescanned::morphs, matched
    // to the decoded meshes by position); the others are dropped, and said so.
    std::set<std::uint64_t> morph_nodes;  // nodes whose mesh keeps its targets
    if (j.contains("meshes") && j["meshes"].is_array()) {
        std::size_t targets = 0, kept = 0;
        std::set<std::string> why;
        std::map<std::pair<std::uint64_t, std::uint64_t>, const MorphPoints*> points_of;
        for (const MorphPoints& mp : morph_points) points_of[{mp.mesh, mp.primitive}] = &mp;
        for (std::size_t mi = 0; mi < j["meshes"].size(); ++mi) {
            json& m = j["meshes"][mi];
            if (!m.is_object() || !m.contains("primitives") || !m["primitives"].is_array())
                continue;
            std::vector<std::pair<std::uint64_t, Prescanned::Morph>> found;
            std::size_t mesh_targets = 0;
            bool keep = true;
            std::optional<std::size_t> count;
            for (std::size_t k = 0; k < m["primitives"].size(); ++k) {
                const json& p = m["primitives"][k];
                const std::size_t n =
                    p.is_object() && p.contains("targets") && p["targets"].is_array()
                        ? p["targets"].size()
                        : 0;
                mesh_targets = std::max(mesh_targets, n);
                if (count && *count != n) {
                    why.insert("primitives of one mesh with different target counts");
                    keep = false;
                }
                count = n;
                if (n == 0) continue;
                const auto it = points_of.find({mi, k});
                MorphPoints plain;  // a plain primitive's own POSITION accessor
                if (it == points_of.end()) {
                    const std::optional<std::uint64_t> fp =
                        p.contains("extensions") ? std::nullopt
                                                 : plain_position_fingerprint(j, p, buffer_data);
                    const json* pa = nullptr;
                    if (fp && p["attributes"].contains("POSITION"))
                        pa = &j["accessors"][p["attributes"]["POSITION"].get<std::size_t>()];
                    if (pa != nullptr && pa->contains("bufferView") && !pa->contains("sparse") &&
                        get_u64(*pa, "componentType") == 5126 &&
                        pa->value("type", std::string()) == "VEC3") {
                        const json& bv = j["bufferViews"][(*pa)["bufferView"].get<std::size_t>()];
                        const std::uint64_t stride =
                            std::max<std::uint64_t>(get_u64(bv, "byteStride"), 12);
                        const std::uint64_t base =
                            get_u64(bv, "byteOffset") + get_u64(*pa, "byteOffset");
                        const std::uint64_t b = get_u64(bv, "buffer");
                        const std::uint64_t cnt = get_u64(*pa, "count");
                        if (b < buffer_data.size() && cnt > 0 &&
                            base + (cnt - 1) * stride + 12 <= buffer_data[b].size()) {
                            plain.fingerprint = *fp;
                            plain.bits.resize(3 * cnt);
                            for (std::size_t i = 0; i < cnt; ++i)
                                std::memcpy(plain.bits.data() + 3 * i,
                                            buffer_data[b].data() + base + i * stride, 12);
                            for (std::uint32_t& x : plain.bits)
                                if (x == 0x80000000u) x = 0;  // -0 as +0
                        }
                    }
                    if (plain.bits.empty()) {
                        why.insert("targets of primitives whose positions cannot be read");
                        keep = false;
                        continue;
                    }
                }
                const MorphPoints& mp = it == points_of.end() ? plain : *it->second;
                const std::size_t points = mp.bits.size() / 3;
                Prescanned::Morph morph;
                morph.positions = mp.bits;
                for (std::size_t t = 0; t < n && keep; ++t) {
                    if (!p["targets"][t].is_object()) continue;
                    for (const auto& [name, index] : p["targets"][t].items()) {
                        if (name != "POSITION" && name != "NORMAL" && name != "TANGENT") {
                            why.insert("target attribute " + name);
                            keep = false;
                            break;
                        }
                        const json* a = index.is_number_unsigned() && j.contains("accessors") &&
                                                index.get<std::uint64_t>() < j["accessors"].size()
                                            ? &j["accessors"][index.get<std::size_t>()]
                                            : nullptr;
                        if (a == nullptr || get_u64(*a, "componentType") != 5126 ||
                            a->value("type", std::string()) != "VEC3" || a->contains("sparse") ||
                            get_u64(*a, "count") != points) {
                            why.insert(
                                "target accessors that are not dense FLOAT VEC3 of the "
                                "payload's point count");
                            keep = false;
                            break;
                        }
                        std::vector<float> d(3 * points, 0.0f);  // no bufferView: zeros
                        if (a->contains("bufferView")) {
                            const json& bv =
                                j["bufferViews"][(*a)["bufferView"].get<std::size_t>()];
                            const std::uint64_t stride =
                                std::max<std::uint64_t>(get_u64(bv, "byteStride"), 12);
                            const std::uint64_t base =
                                get_u64(bv, "byteOffset") + get_u64(*a, "byteOffset");
                            const std::uint64_t b = get_u64(bv, "buffer");
                            if (b >= buffer_data.size() ||
                                (points > 0 &&
                                 base + (points - 1) * stride + 12 > buffer_data[b].size()))
                                return perr("/accessors/" + index.dump(),
                                            "morph target data is outside its buffer");
                            for (std::size_t i = 0; i < points; ++i)
                                std::memcpy(d.data() + 3 * i,
                                            buffer_data[b].data() + base + i * stride, 12);
                        }
                        morph.names.push_back("TARGET_" + num(t) + "_" + name);
                        morph.deltas.push_back(std::move(d));
                    }
                }
                found.emplace_back(mp.fingerprint, std::move(morph));
            }
            targets += mesh_targets;
            if (keep && mesh_targets > 0) {
                json extra = json::object();
                if (m.contains("weights") && m["weights"].is_array() &&
                    m["weights"].size() == mesh_targets)
                    extra["weights"] = m["weights"];
                extra["targets"] = mesh_targets;
                if (m.contains("extras") && m["extras"].is_object() &&
                    m["extras"].contains("targetNames"))
                    extra["targetNames"] = m["extras"]["targetNames"];
                const std::string extras = json{{"meshpost_gltf_morph", extra}}.dump();
                for (auto& [fingerprint, morph] : found) {
                    morph.extras = extras;
                    out.morphs.emplace(fingerprint, std::move(morph));
                }
                kept += mesh_targets;
                if (j.contains("nodes") && j["nodes"].is_array())
                    for (std::size_t n = 0; n < j["nodes"].size(); ++n)
                        if (get_u64(j["nodes"][n], "mesh", ~0ull) == mi) morph_nodes.insert(n);
            }
            for (auto& p : m["primitives"])
                if (p.is_object() && p.contains("targets")) {
                    p.erase("targets");
                    rewritten = true;
                }
            if (m.contains("weights")) m.erase("weights");
        }
        if (targets > kept) {
            std::string reasons;
            for (const std::string& w : why) reasons += (reasons.empty() ? "" : "; ") + w;
            ctx.report(Diagnostic::Kind::Loss,
                       num(targets - kept) + " glTF morph targets are not carried (dropped)" +
                           (reasons.empty() ? std::string() : ": " + reasons));
        }
    }
    {
        std::size_t lost_channels = 0;
        bool sparse = false;
        const json carry =
            carry_skins_and_animations(j, buffer_data, morph_nodes, lost_channels, sparse);
        if (!carry.empty()) out.carried = carry.dump();
        if (lost_channels > 0)
            ctx.report(Diagnostic::Kind::Loss,
                       num(lost_channels) +
                           " glTF animation channels of morph weights are dropped with the "
                           "morph targets");
        if (sparse)
            ctx.report(Diagnostic::Kind::Loss,
                       "sparse substitutions of glTF animation or skin accessors are dropped");
    }
    // Nodes: children in range, one parent at most, no cycles (G10).
    if (j.contains("nodes") && j["nodes"].is_array()) {
        const auto& nodes = j["nodes"];
        std::vector<std::uint64_t> parent(nodes.size(), ~0ull);
        for (std::size_t i = 0; i < nodes.size(); ++i) {
            if (!nodes[i].is_object() || !nodes[i].contains("children")) continue;
            for (const auto& c : nodes[i]["children"]) {
                const std::string ptr = "/nodes/" + num(i) + "/children";
                if (!c.is_number_unsigned() || c.get<std::uint64_t>() >= nodes.size())
                    return perr(ptr, "child index out of range");
                const auto ci = c.get<std::uint64_t>();
                if (parent[ci] != ~0ull)
                    return perr(ptr, "NODE_LOOP: node " + num(ci) + " has two parents (" +
                                         num(parent[ci]) + " and " + num(i) + ")");
                parent[ci] = i;
            }
        }
        for (std::size_t i = 0; i < nodes.size(); ++i) {
            std::uint64_t p = parent[i];
            for (std::size_t steps = 0; p != ~0ull; ++steps, p = parent[p])
                if (p == i || steps > nodes.size())
                    return perr("/nodes/" + num(i), "NODE_LOOP: the node is its own ancestor");
        }
    }
    // Names and integer types of plain primitives' custom attributes, which Draco's
    // decoder drops (issue #21: _FEATURE_ID_n stays itself and an integer).
    if (j.contains("meshes") && j["meshes"].is_array())
        for (const json& m : j["meshes"]) {
            if (!m.is_object() || !m.contains("primitives") || !m["primitives"].is_array())
                continue;
            for (const json& p : m["primitives"]) {
                if (!p.is_object() || !p.contains("attributes") || p.contains("extensions") ||
                    !p["attributes"].is_object())
                    continue;
                std::vector<Prescanned::Custom> names;
                for (const auto& [name, index] : p["attributes"].items()) {
                    if (!name.starts_with("_") || !index.is_number_unsigned()) continue;
                    const json& a = j["accessors"][index.get<std::size_t>()];
                    const std::uint64_t ct = get_u64(a, "componentType");
                    const bool integer_type =
                        ct != 5126 && !(a.contains("normalized") && a["normalized"] == true);
                    names.push_back({name, name.starts_with("_FEATURE_ID_") || integer_type});
                }
                if (names.empty()) continue;
                if (const auto fp = plain_position_fingerprint(j, p, buffer_data))
                    out.custom.emplace(*fp, std::move(names));
            }
        }
    // Plain triangle primitives: read here, Draco sees placeholders (after the node
    // checks: take_plain_primitives walks the scenes' node trees).
    {
        const std::uint64_t index = j.contains("buffers") ? j["buffers"].size() : 0;
        MESHPOST_ASSIGN_OR_RETURN(out.direct, take_plain_primitives(j, buffer_data, index, ctx));
        if (!out.direct.meshes.empty()) {
            if (!j.contains("buffers")) j["buffers"] = json::array();
            j["buffers"].push_back(json{{"byteLength", out.direct.placeholder_bytes.size()},
                                        {"uri", "data:application/octet-stream;base64," +
                                                    base64(out.direct.placeholder_bytes)}});
            rewritten = true;
        }
    }
    // Draco decodes glTF from memory only as GLB: wrap a .gltf's JSON in a GLB
    // (its buffers are data: URIs by now).
    if (rewritten || !is_glb) {
        const std::string dumped = rewritten ? j.dump() : std::string();
        const std::string_view text_out = rewritten ? std::string_view(dumped) : text;
        out.bytes = build_glb(text_out, is_glb ? glb.bin : std::span<const std::uint8_t>{},
                              is_glb && glb.has_bin);
    } else {
        out.bytes.assign(bytes.begin(), bytes.end());
    }
    out.rewritten = rewritten;
    return out;
}

std::array<float, 9> uv_matrix(const draco::TextureTransform& t) {
    // KHR_texture_transform: T * R * S with R = mat3(cos, sin, 0, -sin, cos, 0, 0, 0, 1)
    // (GLSL, column-major), stored column-major.
    const double c = std::cos(t.rotation()), s = std::sin(t.rotation());
    const double sx = t.IsScaleSet() ? t.scale()[0] : 1, sy = t.IsScaleSet() ? t.scale()[1] : 1;
    const double tx = t.IsOffsetSet() ? t.offset()[0] : 0, ty = t.IsOffsetSet() ? t.offset()[1] : 0;
    return {static_cast<float>(c * sx),  static_cast<float>(s * sx), 0.0f,
            static_cast<float>(-s * sy), static_cast<float>(c * sy), 0.0f,
            static_cast<float>(tx),      static_cast<float>(ty),     1.0f};
}

std::string extras_of(const json& obj) {
    if (!obj.is_object()) return {};
    json e = json::object();
    for (const char* key : {"extras", "extensions"})
        if (obj.contains(key)) e[key] = obj[key];
    return e.empty() ? std::string() : e.dump();
}

// What the glTF writer needs to write a material of the document again as it was
// (issue #21): {"material": the material verbatim, "textures": {"<input texture index>":
// {"texture": the texture, its "source" (and any extension's "source") the Scene
// texture of that image, "sampler": the sampler object if it has one}}}. Texture slots
// that cannot be kept (index out of range, image without bytes) are removed from the
// carried material and named in `lost`.
json carry_material(const json& doc, const json& material,
                    const std::vector<std::int64_t>& texture_of_image,
                    std::set<std::string>& lost) {
    const json none = json::array();
    const json& textures =
        doc.contains("textures") && doc["textures"].is_array() ? doc["textures"] : none;
    const json& samplers =
        doc.contains("samplers") && doc["samplers"].is_array() ? doc["samplers"] : none;
    json carried = {{"material", material}, {"textures", json::object()}};
    json& slots_used = carried["textures"];
    auto map_source = [&](json& holder) -> bool {  // false: the image has no bytes here
        if (!holder.is_object() || !holder.contains("source")) return true;
        const json& s = holder["source"];
        if (!s.is_number_unsigned() || s.get<std::uint64_t>() >= texture_of_image.size() ||
            texture_of_image[s.get<std::size_t>()] < 0)
            return false;
        holder["source"] = texture_of_image[s.get<std::size_t>()];
        return true;
    };
    gltf::for_each_texture_slot(carried["material"], [&](json& slot, const std::string& where) {
        const json& index = slot["index"];
        if (!index.is_number_unsigned() || index.get<std::uint64_t>() >= textures.size()) {
            lost.insert(where + " (texture index " + index.dump() + " out of range)");
            return false;
        }
        const std::string t = num(index.get<std::uint64_t>());
        if (!slots_used.contains(t)) {
            json tex = textures[index.get<std::size_t>()];
            bool ok = tex.is_object() && map_source(tex);
            if (ok && tex.contains("extensions") && tex["extensions"].is_object())
                for (auto& [name, ext] : tex["extensions"].items()) ok = ok && map_source(ext);
            if (!ok) {
                lost.insert(where + " (texture " + t + ": its image has no bytes here)");
                return false;
            }
            json entry = {{"texture", tex}};
            if (tex.contains("sampler") && tex["sampler"].is_number_unsigned() &&
                tex["sampler"].get<std::uint64_t>() < samplers.size())
                entry["sampler"] = samplers[tex["sampler"].get<std::size_t>()];
            entry["texture"].erase("sampler");
            slots_used[t] = std::move(entry);
        }
        return true;
    });
    return carried;
}

// A node's extras_json: its extras and extensions, and its camera object (the
// writer puts it back into "cameras" and points the node at it).
std::string node_extras(const json& node, const json& doc) {
    json e = json::parse(extras_of(node).empty() ? "{}" : extras_of(node));
    const auto cams = doc.find("cameras");
    if (node.is_object() && node.contains("camera") && node["camera"].is_number_unsigned() &&
        cams != doc.end() && cams->is_array() && node["camera"].get<std::size_t>() < cams->size())
        e["camera"] = (*cams)[node["camera"].get<std::size_t>()];
    return e.empty() ? std::string() : e.dump();
}

// For each node of Draco's decoded scene, the document node it is, or {} when that
// cannot be told. Draco's decoder numbers the nodes in preorder from the scene roots,
// children in order; the result is checked child by child against the decoded scene.
std::vector<std::int64_t> json_nodes_of_scene(const draco::Scene& ds, const json& j) {
    if (!j.contains("nodes") || !j["nodes"].is_array()) return {};
    const json& nodes = j["nodes"];
    std::vector<std::int64_t> order;
    std::vector<bool> seen(nodes.size(), false);
    std::vector<std::uint64_t> stack;
    auto visit = [&](std::uint64_t root) {
        stack.push_back(root);
        while (!stack.empty()) {
            const std::uint64_t n = stack.back();
            stack.pop_back();
            if (n >= nodes.size() || seen[n]) continue;
            seen[n] = true;
            order.push_back(static_cast<std::int64_t>(n));
            const json& node = nodes[n];
            if (!node.is_object() || !node.contains("children") || !node["children"].is_array())
                continue;
            const json& ch = node["children"];
            for (std::size_t k = ch.size(); k-- > 0;)
                if (ch[k].is_number_unsigned()) stack.push_back(ch[k].get<std::uint64_t>());
        }
    };
    const std::uint64_t scene = get_u64(j, "scene", 0);
    if (j.contains("scenes") && j["scenes"].is_array() && scene < j["scenes"].size() &&
        j["scenes"][scene].contains("nodes"))
        for (const json& r : j["scenes"][scene]["nodes"])
            if (r.is_number_unsigned()) visit(r.get<std::uint64_t>());
    if (order.size() != static_cast<std::size_t>(ds.NumNodes())) return {};
    std::vector<std::int64_t> scene_of(nodes.size(), -1);
    for (std::size_t i = 0; i < order.size(); ++i)
        scene_of[static_cast<std::size_t>(order[i])] = static_cast<std::int64_t>(i);
    for (std::size_t i = 0; i < order.size(); ++i) {
        const draco::SceneNode* dn =
            ds.GetNode(draco::SceneNodeIndex(static_cast<std::uint32_t>(i)));
        const json& node = nodes[static_cast<std::size_t>(order[i])];
        const json none = json::array();
        const json& ch = node.contains("children") ? node["children"] : none;
        if (static_cast<std::size_t>(dn->NumChildren()) != ch.size()) return {};
        for (int k = 0; k < dn->NumChildren(); ++k)
            if (static_cast<std::int64_t>(dn->Child(k).value()) !=
                scene_of[ch[static_cast<std::size_t>(k)].get<std::size_t>()])
                return {};
    }
    return order;
}

// The carried skins and animations (carry_skins_and_animations) with node indices of
// the decoded scene instead of the document's; nullopt when the scene's nodes are not
// known (json_node_of empty) or a skin's joint is not among them. Animation channels
// of nodes outside the scene go.
std::optional<std::string> renumber_carried_nodes(const std::string& carried,
                                                  const std::vector<std::int64_t>& json_node_of) {
    if (json_node_of.empty()) return std::nullopt;
    json all = json::parse(carried, nullptr, false);
    if (!all.is_object() || !all.contains("meshpost_gltf_carry")) return std::nullopt;
    json& c = all["meshpost_gltf_carry"];
    std::map<std::uint64_t, std::size_t> scene_of;
    for (std::size_t i = 0; i < json_node_of.size(); ++i)
        scene_of[static_cast<std::uint64_t>(json_node_of[i])] = i;
    auto node = [&](const json& v) -> std::optional<std::size_t> {
        if (!v.is_number_unsigned()) return std::nullopt;
        const auto it = scene_of.find(v.get<std::uint64_t>());
        if (it == scene_of.end()) return std::nullopt;
        return it->second;
    };
    if (c.contains("skins"))
        for (json& sk : c["skins"]) {
            if (sk.contains("skeleton")) {
                const auto n = node(sk["skeleton"]);
                if (!n) return std::nullopt;
                sk["skeleton"] = *n;
            }
            if (sk.contains("joints"))
                for (json& jt : sk["joints"]) {
                    const auto n = node(jt);
                    if (!n) return std::nullopt;
                    jt = *n;
                }
        }
    json skins = json::object();
    for (const auto& [k, v] : c["node_skins"].items())
        if (const auto n = node(json(std::stoull(k)))) skins[num(*n)] = v;
    c["node_skins"] = std::move(skins);
    if (c.contains("animations")) {
        json kept = json::array();
        for (json& an : c["animations"]) {
            json channels = json::array();
            for (json& ch : an["channels"]) {
                if (ch.contains("target") && ch["target"].contains("node")) {
                    const auto n = node(ch["target"]["node"]);
                    if (!n) continue;
                    ch["target"]["node"] = *n;
                }
                channels.push_back(std::move(ch));
            }
            an["channels"] = std::move(channels);
            if (!an["channels"].empty()) kept.push_back(std::move(an));
        }
        c["animations"] = std::move(kept);
    }
    c["nodes"] = json_node_of.size();
    return all.dump();
}

Result<Scene> convert_scene(const draco::Scene& ds, Prescanned& pre, const ReadContext& ctx) {
    Scene out;
    const json& j = pre.doc;
    const std::vector<std::int64_t> json_node_of = json_nodes_of_scene(ds, j);
    if (j.contains("asset") && j["asset"].contains("copyright") &&
        j["asset"]["copyright"].is_string())
        out.header_comment = j["asset"]["copyright"].get<std::string>();
    if (!pre.carried.empty()) {
        if (std::optional<std::string> c = renumber_carried_nodes(pre.carried, json_node_of))
            out.extras_json = std::move(*c);
        else
            ctx.report(Diagnostic::Kind::Loss,
                       "glTF skins and animations are dropped: the decoded node tree does not "
                       "match the document's");
    }
    if (j.contains("scenes") && j["scenes"].is_array() && !j["scenes"].empty()) {
        const std::size_t si = get_u64(j, "scene", 0);
        if (si < j["scenes"].size()) out.name = j["scenes"][si].value("name", std::string());
        if (j["scenes"].size() > 1)
            ctx.report(Diagnostic::Kind::Loss,
                       num(j["scenes"].size() - 1) +
                           " glTF scenes other than the default are not carried");
    }
    // Textures.
    const draco::TextureLibrary& tl = ds.GetMaterialLibrary().GetTextureLibrary();
    std::map<const draco::Texture*, std::int32_t> tex_index;
    for (std::size_t i = 0; i < tl.NumTextures(); ++i) {
        const draco::Texture* t = tl.GetTexture(static_cast<int>(i));
        Texture mt;
        mt.mime_type = t->source_image().mime_type();
        mt.data = t->source_image().encoded_data();
        mt.name = t->source_image().filename();
        if (tl.NumTextures() == pre.image_uris.size()) {
            mt.uri = pre.image_uris[i];
            if (mt.data.empty()) mt.data = pre.image_data[i];
            if (mt.mime_type.empty()) mt.mime_type = pre.image_mime[i];
        }
        tex_index[t] = static_cast<std::int32_t>(out.textures.size());
        out.textures.push_back(std::move(mt));
    }
    // Every image of the document as a Scene texture (Draco keeps only those its
    // materials use), for the glTF writer's texture slots.
    std::vector<std::int64_t> texture_of_image(pre.image_data.size(), -1);
    {
        std::vector<bool> claimed(out.textures.size(), false);
        for (std::size_t i = 0; i < pre.image_data.size(); ++i) {
            if (pre.image_data[i].empty()) continue;
            for (std::size_t t = 0; t < out.textures.size() && texture_of_image[i] < 0; ++t)
                if (!claimed[t] && out.textures[t].data == pre.image_data[i]) {
                    claimed[t] = true;
                    texture_of_image[i] = static_cast<std::int64_t>(t);
                }
            const std::string image_name = j.contains("images") && j["images"][i].is_object()
                                               ? j["images"][i].value("name", std::string())
                                               : std::string();
            if (texture_of_image[i] >= 0) {
                if (!image_name.empty())
                    out.textures[static_cast<std::size_t>(texture_of_image[i])].name = image_name;
                continue;
            }
            Texture mt;
            mt.uri = pre.image_uris[i];
            mt.data = pre.image_data[i];
            mt.mime_type = pre.image_mime[i];
            mt.name = image_name;
            texture_of_image[i] = static_cast<std::int64_t>(out.textures.size());
            out.textures.push_back(std::move(mt));
            claimed.push_back(true);
        }
    }
    // Materials.
    const draco::MaterialLibrary& ml = ds.GetMaterialLibrary();
    const json* jmats =
        (j.contains("materials") && j["materials"].is_array()) ? &j["materials"] : nullptr;
    std::set<std::string> lost_maps, lost_slots;
    const bool carried_materials = jmats && ml.NumMaterials() == jmats->size();
    for (std::size_t i = 0; i < ml.NumMaterials(); ++i) {
        const draco::Material* m = ml.GetMaterial(static_cast<int>(i));
        Material mm;
        mm.name = m->GetName();
        const auto c = m->GetColorFactor();
        mm.base_color = {c[0], c[1], c[2], c[3]};
        const auto e = m->GetEmissiveFactor();
        mm.emissive = {e[0], e[1], e[2]};
        mm.metallic = m->GetMetallicFactor();
        mm.roughness = m->GetRoughnessFactor();
        mm.double_sided = m->GetDoubleSided();
        mm.alpha_cutoff = m->GetAlphaCutoff();
        switch (m->GetTransparencyMode()) {
            case draco::Material::TRANSPARENCY_MASK:
                mm.alpha_mode = "MASK";
                break;
            case draco::Material::TRANSPARENCY_BLEND:
                mm.alpha_mode = "BLEND";
                break;
            default:
                mm.alpha_mode = "OPAQUE";
                break;
        }
        json filters;  // of the base colour texture, when the sampler gives them
        for (std::size_t k = 0; k < m->NumTextureMaps(); ++k) {
            const draco::TextureMap* tm = m->GetTextureMapByIndex(static_cast<int>(k));
            if (tm == nullptr) continue;
            if (tm->type() != draco::TextureMap::COLOR) {
                static const char* kNames[] = {
                    "generic",           "opacity", "opacity", "metallic",  "roughness",
                    "metallicRoughness", "normal",  "normal",  "occlusion", "emissive"};
                const int t = static_cast<int>(tm->type());
                lost_maps.insert(t >= 0 && t < 10 ? kNames[t] : "extension");
                continue;
            }
            const auto it = tex_index.find(tm->texture());
            if (it == tex_index.end()) continue;
            mm.base_color_texture = it->second;
            mm.base_color_texcoord = static_cast<std::uint32_t>(std::max(0, tm->tex_coord_index()));
            // KHR_texture_transform's texCoord, when given, overrides the slot's.
            if (tm->texture_transform().IsTexCoordSet())
                mm.base_color_texcoord =
                    static_cast<std::uint32_t>(std::max(0, tm->texture_transform().tex_coord()));
            Texture& tex = out.textures[static_cast<std::size_t>(it->second)];
            tex.repeat_s = tm->wrapping_mode().s != draco::TextureMap::CLAMP_TO_EDGE;
            tex.repeat_t = tm->wrapping_mode().t != draco::TextureMap::CLAMP_TO_EDGE;
            if (!draco::TextureTransform::IsDefault(tm->texture_transform()))
                mm.texture_transform = uv_matrix(tm->texture_transform());
            if (tm->min_filter() != draco::TextureMap::UNSPECIFIED ||
                tm->mag_filter() != draco::TextureMap::UNSPECIFIED)
                filters = json::array(
                    {static_cast<int>(tm->min_filter()), static_cast<int>(tm->mag_filter())});
        }
        if (jmats && ml.NumMaterials() == jmats->size()) {
            mm.extras_json = extras_of((*jmats)[i]);
            // The whole material with its textures and samplers, for glTF output.
            json ex = mm.extras_json.empty() ? json::object() : json::parse(mm.extras_json);
            ex["meshpost_gltf_material"] =
                carry_material(j, (*jmats)[i], texture_of_image, lost_slots);
            mm.extras_json = ex.dump();
        }
        // The base colour texture's sampler filters, for the glTF writer (Texture keeps
        // only the wrap modes, and a texture may be sampled differently per material).
        if (!filters.is_null()) {
            json ex = mm.extras_json.empty() ? json::object() : json::parse(mm.extras_json);
            ex["meshpost_base_color_filters"] = filters;
            mm.extras_json = ex.dump();
        }
        out.materials.push_back(std::move(mm));
    }
    if (!lost_maps.empty()) {
        std::string names;
        for (const auto& n : lost_maps) names += (names.empty() ? "" : ", ") + n;
        ctx.report(Diagnostic::Kind::Loss,
                   carried_materials
                       ? "glTF material textures other than base colour are kept in glTF/GLB "
                         "output only (other formats drop them): " +
                             names
                       : "glTF material textures other than base colour are not carried (the "
                         "decoded materials do not match the document's): " +
                             names);
    }
    if (!lost_slots.empty()) {
        std::string names;
        for (const auto& n : lost_slots) names += (names.empty() ? "" : ", ") + n;
        ctx.report(Diagnostic::Kind::Loss, "glTF material texture slots dropped: " + names);
    }
    // Shapes: one per (Draco mesh = glTF primitive, material).
    std::map<std::pair<std::uint32_t, int>, std::uint32_t> shape_of;
    std::vector<std::string> mesh_names(static_cast<std::size_t>(ds.NumMeshes()));
    for (int g = 0; g < ds.NumMeshGroups(); ++g) {
        const draco::MeshGroup* mg =
            ds.GetMeshGroup(draco::MeshGroupIndex(static_cast<std::uint32_t>(g)));
        for (int k = 0; k < mg->NumMeshInstances(); ++k) {
            const auto mi = mg->GetMeshInstance(k).mesh_index.value();
            if (mi < mesh_names.size() && mesh_names[mi].empty()) mesh_names[mi] = mg->GetName();
        }
    }
    std::size_t welded = 0, weld_prims = 0, points_only = 0;
    std::set<std::string> lost_custom;  // custom attributes Draco's decoder dropped
    std::vector<Mesh> converted(static_cast<std::size_t>(ds.NumMeshes()));
    std::vector<std::uint32_t> taken_from(pre.direct.meshes.size(), kInvalidIndex);
    std::vector<bool> done(converted.size(), false);
    std::vector<std::string> morph_extras(converted.size());  // by Draco mesh
    std::size_t morph_lost = 0;  // primitives whose targets could not be matched
    auto attach_morph = [&](std::uint32_t mesh_index, std::uint64_t fingerprint) {
        if (pre.morphs.count(fingerprint) == 0) return;
        const auto [lo, hi] = pre.morphs.equal_range(fingerprint);
        bool same = true;
        for (auto it = lo; it != hi; ++it) same = same && it->second == lo->second;
        if (same && attach_morph_targets(converted[mesh_index], lo->second))
            morph_extras[mesh_index] = lo->second.extras;
        else
            ++morph_lost;
    };
    auto shape_for = [&](std::uint32_t mesh_index, int material) -> Result<std::uint32_t> {
        if (mesh_index >= converted.size())
            return make_error(
                ErrorCode::Parse,
                "Draco scene references mesh " + num(mesh_index) + " of " + num(converted.size()),
                ctx.at());
        if (material < 0 || static_cast<std::size_t>(material) >= out.materials.size())
            material = -1;
        const auto key = std::make_pair(mesh_index, material);
        if (const auto it = shape_of.find(key); it != shape_of.end()) return it->second;
        const draco::Mesh& dm = ds.GetMesh(draco::MeshIndex(mesh_index));
        if (!done[mesh_index]) {
            if (const auto id = placeholder_id(dm, pre.direct)) {
                // Moved out on first use; Draco gives one mesh per placeholder.
                if (taken_from[*id] == kInvalidIndex) {
                    converted[mesh_index] = std::move(pre.direct.meshes[*id]);
                    taken_from[*id] = mesh_index;
                    const Mesh& cm = converted[mesh_index];
                    std::vector<std::array<std::uint32_t, 3>> points(cm.vertex_count());
                    for (std::size_t v = 0; v < cm.vertex_count(); ++v)
                        std::memcpy(points[v].data(), &cm.positions[v], 12);
                    attach_morph(mesh_index,
                                 position_set_fingerprint(std::move(points), cm.face_count()));
                } else {
                    converted[mesh_index] = converted[taken_from[*id]];
                    morph_extras[mesh_index] = morph_extras[taken_from[*id]];
                }
                done[mesh_index] = true;
            } else if (looks_like_placeholder(dm, pre.direct)) {
                return make_error(ErrorCode::Internal,
                                  "a glTF placeholder mesh came back from Draco changed", ctx.at());
            }
        }
        if (!done[mesh_index]) {
            FromDracoOptions opt;
            opt.what = "glTF primitive";
            opt.weld_duplicate_positions = true;
            opt.report_weld = false;
            MESHPOST_ASSIGN_OR_RETURN(converted[mesh_index], mesh_from_draco(dm, ctx, opt));
            // The payload's position grid (KHR_draco_mesh_compression), in the mesh's own
            // coordinates (node transforms apply on top); ambiguous matches give none.
            const std::uint64_t fingerprint = position_fingerprint(dm);
            // Custom attributes by their document names (Draco calls them _GENERIC_n,
            // and keeps only the first in name order), integer ids never blended; when
            // the primitive is known without doubt.
            if (pre.custom.count(fingerprint) == 1) {
                const auto& names = pre.custom.find(fingerprint)->second;
                std::vector<AttributeChannel*> generic;
                for (AttributeChannel& ch : converted[mesh_index].attributes)
                    if (ch.kind == AttributeKind::Generic && ch.name.starts_with("_GENERIC_"))
                        generic.push_back(&ch);
                if (generic.size() <= names.size()) {
                    for (std::size_t k = 0; k < generic.size(); ++k) {
                        generic[k]->name = names[k].name;
                        if (names[k].integer) generic[k]->kind = AttributeKind::Id;
                    }
                    for (std::size_t k = generic.size(); k < names.size(); ++k)
                        lost_custom.insert(names[k].name);
                }
            }
            attach_morph(mesh_index, fingerprint);
            if (pre.grids.count(fingerprint) >= 1) {
                const auto [lo, hi] = pre.grids.equal_range(fingerprint);
                bool same = true;
                for (auto it = lo; it != hi; ++it)
                    same = same && it->second.step == lo->second.step &&
                           it->second.bits == lo->second.bits;
                if (same) converted[mesh_index].quantization = lo->second;
            }
            const draco::PointAttribute* pos =
                dm.GetNamedAttribute(draco::GeometryAttribute::POSITION);
            const std::size_t w = pos->size() - converted[mesh_index].vertex_count();
            if (w > 0) welded += w, ++weld_prims;
            done[mesh_index] = true;
        }
        Shape s;
        s.name = mesh_names[mesh_index];
        s.mesh = converted[mesh_index];
        s.material = material;
        s.source_node = "glTF primitive";
        s.extras_json = morph_extras[mesh_index];
        if (dm.num_faces() == 0) {
            s.mode = PrimitiveMode::Points;
            ++points_only;
        }
        if (material >= 0)
            s.solid = !out.materials[static_cast<std::size_t>(material)].double_sided;
        const auto id = static_cast<std::uint32_t>(out.shapes.size());
        out.shapes.push_back(std::move(s));
        shape_of[key] = id;
        return id;
    };
    // Nodes.
    const json* jnodes = (j.contains("nodes") && j["nodes"].is_array()) ? &j["nodes"] : nullptr;
    for (int n = 0; n < ds.NumNodes(); ++n) {
        const draco::SceneNode* dn =
            ds.GetNode(draco::SceneNodeIndex(static_cast<std::uint32_t>(n)));
        Node node;
        node.name = dn->GetName();
        node.kind = NodeKind::Transform;
        const draco::TrsMatrix& trs = dn->GetTrsMatrix();
        if (trs.MatrixSet()) {
            const Eigen::Matrix4d m = trs.Matrix().value();
            std::array<double, 16> a{};
            for (int c = 0; c < 4; ++c)
                for (int r = 0; r < 4; ++r) a[c * 4 + r] = m(r, c);
            node.transform.matrix = a;
        } else {
            if (trs.TranslationSet()) {
                const Eigen::Vector3d t = trs.Translation().value();
                node.transform.translation = {t.x(), t.y(), t.z()};
            }
            if (trs.RotationSet()) {
                const Eigen::Quaterniond q = trs.Rotation().value();
                node.transform.rotation = {q.x(), q.y(), q.z(), q.w()};
            }
            if (trs.ScaleSet()) {
                const Eigen::Vector3d s = trs.Scale().value();
                node.transform.scale = {s.x(), s.y(), s.z()};
            }
        }
        const draco::MeshGroupIndex gi = dn->GetMeshGroupIndex();
        if (gi != draco::kInvalidMeshGroupIndex) {
            if (gi.value() >= static_cast<std::uint32_t>(ds.NumMeshGroups()))
                return make_error(ErrorCode::Parse, "node " + num(n) + " uses a missing mesh",
                                  ctx.at());
            const draco::MeshGroup* mg = ds.GetMeshGroup(gi);
            for (int k = 0; k < mg->NumMeshInstances(); ++k) {
                const auto& inst = mg->GetMeshInstance(k);
                MESHPOST_ASSIGN_OR_RETURN(const std::uint32_t sid,
                                          shape_for(inst.mesh_index.value(), inst.material_index));
                node.shapes.push_back(sid);
            }
        }
        for (int c = 0; c < dn->NumChildren(); ++c) {
            const std::uint32_t ci = dn->Child(c).value();
            if (ci >= static_cast<std::uint32_t>(ds.NumNodes()))
                return make_error(ErrorCode::Parse, "node " + num(n) + " child out of range",
                                  ctx.at());
            node.children.push_back(ci);
        }
        // Extras by the node map; without one, by index when the counts agree (as
        // before the map existed; skins and animations are not carried then).
        if (jnodes && !json_node_of.empty())
            node.extras_json = node_extras((*jnodes)[static_cast<std::size_t>(json_node_of[n])], j);
        else if (jnodes && static_cast<std::size_t>(ds.NumNodes()) == jnodes->size())
            node.extras_json = node_extras((*jnodes)[n], j);
        out.nodes.push_back(std::move(node));
    }
    for (const draco::SceneNodeIndex& r : ds.GetRootNodeIndices()) {
        if (r.value() >= out.nodes.size())
            return make_error(ErrorCode::Parse, "root node out of range", ctx.at());
        out.roots.push_back(r.value());
    }
    // Meshes no node uses: keep them as shapes too (nothing is dropped silently).
    std::size_t orphan = 0;
    for (std::uint32_t m = 0; m < converted.size(); ++m)
        if (!done[m]) {
            MESHPOST_TRY(shape_for(m, -1));
            ++orphan;
        }
    if (orphan > 0)
        ctx.report(Diagnostic::Kind::Note,
                   num(orphan) + " glTF primitives are used by no node; kept as unplaced shapes");
    if (welded > 0)
        ctx.report(Diagnostic::Kind::Repair,
                   "welded " + num(welded) + " duplicate positions in " + num(weld_prims) +
                       " primitives into one vertex each for connectivity; other attributes keep "
                       "their values per corner");
    if (!lost_custom.empty()) {
        std::string names;
        for (const auto& n : lost_custom) names += (names.empty() ? "" : ", ") + n;
        ctx.report(Diagnostic::Kind::Loss,
                   "glTF custom attributes dropped (Draco's glTF decoder reads one custom "
                   "attribute a primitive, the first by name): " +
                       names);
    }
    if (points_only > 0)
        ctx.report(Diagnostic::Kind::Note,
                   num(points_only) +
                       " glTF primitives have no triangles (points); they pass through unrefined");
    if (morph_lost > 0)
        ctx.report(Diagnostic::Kind::Loss,
                   "the morph targets of " + num(morph_lost) +
                       " glTF primitives are dropped: their decoded vertices do not match the "
                       "payload's points one to one by position");
    return out;
}

// A private temporary .glb (mkstemps: created exclusively), removed on scope exit.
struct TempGlb {
    std::string path;
    TempGlb() = default;
    TempGlb(TempGlb&& o) noexcept : path(std::move(o.path)) { o.path.clear(); }
    TempGlb& operator=(TempGlb&&) = delete;
    TempGlb(const TempGlb&) = delete;
    ~TempGlb() {
        if (!path.empty()) std::remove(path.c_str());
    }
    static Result<TempGlb> create(std::span<const std::uint8_t> bytes, const ReadContext& ctx) {
        std::error_code ec;
        std::filesystem::path dir = std::filesystem::temp_directory_path(ec);
        if (ec) dir = "/tmp";
        std::string name = (dir / "meshpost-gltf-XXXXXX.glb").string();
        const int fd = ::mkstemps(name.data(), 4);
        if (fd < 0)
            return make_error(ErrorCode::Io, "cannot create a temporary file in " + dir.string(),
                              ctx.at());
        TempGlb t;
        t.path = name;
        std::size_t done = 0;
        while (done < bytes.size()) {
            const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
            if (n <= 0) {
                ::close(fd);
                return make_error(ErrorCode::Io, "cannot write the temporary file " + name,
                                  ctx.at());
            }
            done += static_cast<std::size_t>(n);
        }
        if (::close(fd) != 0)
            return make_error(ErrorCode::Io, "cannot write the temporary file " + name, ctx.at());
        return t;
    }
};

}  // namespace

std::string percent_decode(const std::string& s) {
    std::string out;
    for (std::size_t i = 0; i < s.size(); ++i) {
        if (s[i] == '%' && i + 2 < s.size() &&
            std::isxdigit(static_cast<unsigned char>(s[i + 1])) &&
            std::isxdigit(static_cast<unsigned char>(s[i + 2]))) {
            out += static_cast<char>(std::stoi(s.substr(i + 1, 2), nullptr, 16));
            i += 2;
        } else {
            out += s[i];
        }
    }
    return out;
}

// G8: only plain relative paths below the input's directory.
bool is_safe_relative(const std::string& path) {
    if (path.empty() || path[0] == '/' || path[0] == '\\' || path.find('\\') != std::string::npos)
        return false;
    const auto colon = path.find(':');
    if (colon != std::string::npos) return false;  // scheme or drive letter
    for (const auto& part : std::filesystem::path(path))
        if (part == "..") return false;
    return true;
}

std::string gltf_only_content(const Scene& scene) {
    std::string what;
    auto add = [&what](std::size_t n, const char* one, const char* many) {
        if (n == 0) return;
        what += (what.empty() ? "" : ", ") + std::to_string(n) + " " + (n == 1 ? one : many);
    };
    if (!scene.extras_json.empty()) {
        const json all = json::parse(scene.extras_json, nullptr, false);
        if (all.is_object() && all.contains("meshpost_gltf_carry")) {
            const json& c = all["meshpost_gltf_carry"];
            auto size = [&c](const char* key) -> std::size_t {
                return c.is_object() && c.contains(key) && c[key].is_array() ? c[key].size() : 0;
            };
            add(size("animations"), "glTF animation", "glTF animations");
            add(size("skins"), "glTF skin", "glTF skins");
        }
    }
    std::size_t cameras = 0;
    for (const Node& n : scene.nodes) {
        if (n.extras_json.empty() || n.extras_json.find("\"camera\"") == std::string::npos)
            continue;
        const json e = json::parse(n.extras_json, nullptr, false);
        cameras += e.is_object() && e.contains("camera");
    }
    add(cameras, "node with a glTF camera", "nodes with glTF cameras");
    if (what.empty()) return what;
    return what + " dropped (only glTF/GLB output keeps them)";
}

Result<Scene> read_gltf(std::span<const std::uint8_t> bytes, const ReadContext& ctx) {
    return guard_exceptions(
        {.out_of_memory = "out of memory while decoding glTF",
         .threw = "glTF decoder failed: ",
         .threw_code = ErrorCode::Parse},
        ctx.at(), [&]() -> Result<Scene> {
            MESHPOST_ASSIGN_OR_RETURN(Prescanned pre, prescan(bytes, ctx));
            MESHPOST_ASSIGN_OR_RETURN(const TempGlb tmp, TempGlb::create(pre.bytes, ctx));
            auto decoded = draco::ReadSceneFromFile(tmp.path);
            if (!decoded.ok())
                return make_error(
                    ErrorCode::Parse,
                    "glTF decode (Draco/tinygltf) failed: " + decoded.status().error_msg_string(),
                    ctx.at());
            return convert_scene(*decoded.value(), pre, ctx);
        });
}

}  // namespace meshpost::detail
