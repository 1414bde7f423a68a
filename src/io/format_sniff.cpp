// SPDX-License-Identifier: Apache-2.0
// Format names and detection: the one table of extensions and --to names
// (format_names), the format from a file's first bytes (sniff_format) or from its
// extension (format_from_extension). io.cpp asks the content first.
#include <algorithm>
#include <cctype>
#include <cstring>
#include <filesystem>
#include <string>

#include "meshpost/format.h"
#include "meshpost/io.h"

namespace meshpost {

namespace {

// The one table of format names: extensions and --to names. Canonical names first, in the
// order `meshpost formats` lists them, then the aliases (what == nullptr).
constexpr FormatName kNames[] = {
    {"glb", Format::Glb, false, "glTF 2.0 binary (meshes, materials, textures, node tree)"},
    {"gltf", Format::Gltf, false, "glTF 2.0 JSON with a .bin beside it"},
    {"drc", Format::Drc, false, "Draco (one mesh; nodes are flattened)"},
    {"wrl", Format::Vrml, false, "VRML97 (IndexedFaceSet, Appearance, Transform, DEF/USE)"},
    {"wrz", Format::Vrml, true, "VRML97, gzip-compressed"},
    {"x3d", Format::X3d, false, "X3D XML encoding"},
    {"x3dz", Format::X3d, true, "X3D XML, gzip-compressed"},
    {"x3dv", Format::X3dv, false, "X3D classic VRML encoding"},
    {"x3dvz", Format::X3dv, true, "X3D classic, gzip-compressed"},
    {"obj", Format::Obj, false, "Wavefront OBJ (positions, normals, UVs; 6 decimals)"},
    {"ply", Format::Ply, false, "PLY binary (positions, normals, 8-bit colours, per-corner UVs)"},
    {"off", Format::Off, false, "OFF (positions only)"},
    {"stl", Format::Stl, false, "binary STL (positions only, unindexed)"},
    // Aliases.
    {"vrml", Format::Vrml, false, nullptr},
    {"vrml97", Format::Vrml, false, nullptr},
    {"wrl.gz", Format::Vrml, true, nullptr},
    {"x3d.gz", Format::X3d, true, nullptr},
    {"x3dv.gz", Format::X3dv, true, nullptr},
    {"obj.gz", Format::Obj, true, nullptr},
    {"ply.gz", Format::Ply, true, nullptr},
    {"off.gz", Format::Off, true, nullptr},
    {"stl.gz", Format::Stl, true, nullptr},
};

}  // namespace

std::span<const FormatName> format_names() noexcept { return kNames; }

const char* display_name(Format format) noexcept {
    switch (format) {
        case Format::Auto:
            return "unknown format";
        case Format::Obj:
            return "OBJ";
        case Format::Ply:
            return "PLY";
        case Format::Off:
            return "OFF";
        case Format::Stl:
            return "STL";
        case Format::Drc:
            return "Draco";
        case Format::Gltf:
            return "glTF";
        case Format::Glb:
            return "GLB";
        case Format::Vrml:
            return "VRML97";
        case Format::X3d:
            return "X3D";
        case Format::X3dv:
            return "X3D classic";
    }
    return "unknown format";
}

const char* to_string(Format format) noexcept {
    switch (format) {
        case Format::Auto:
            return "auto";
        case Format::Obj:
            return "obj";
        case Format::Ply:
            return "ply";
        case Format::Off:
            return "off";
        case Format::Stl:
            return "stl";
        case Format::Drc:
            return "drc";
        case Format::Gltf:
            return "gltf";
        case Format::Glb:
            return "glb";
        case Format::Vrml:
            return "vrml";
        case Format::X3d:
            return "x3d";
        case Format::X3dv:
            return "x3dv";
    }
    return "auto";
}

Format format_from_extension(std::string_view path) noexcept {
    std::string s(path);
    std::transform(s.begin(), s.end(), s.begin(),
                   [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    if (s.ends_with(".gz")) s.resize(s.size() - 3);
    const auto dot = s.rfind('.');
    const std::string ext = dot == std::string::npos ? s : s.substr(dot + 1);
    for (const FormatName& n : kNames)
        if (ext == n.name) return n.format;
    return Format::Auto;
}

Format sniff_format(std::span<const std::uint8_t> head) noexcept {
    auto starts = [&](const char* magic) {
        const std::size_t n = std::strlen(magic);
        return head.size() >= n && std::memcmp(head.data(), magic, n) == 0;
    };
    std::size_t skip = 0;
    if (starts("\xEF\xBB\xBF")) skip = 3;  // UTF-8 BOM
    const std::span<const std::uint8_t> h = head.subspan(std::min(skip, head.size()));
    auto hstarts = [&](const char* magic) {
        const std::size_t n = std::strlen(magic);
        return h.size() >= n && std::memcmp(h.data(), magic, n) == 0;
    };
    if (starts("DRACO")) return Format::Drc;
    if (starts("glTF")) return Format::Glb;
    if (hstarts("#VRML")) return Format::Vrml;
    if (hstarts("#X3D")) return Format::X3dv;
    if (hstarts("ply\n") || hstarts("ply\r")) return Format::Ply;
    if (hstarts("solid ") && head.size() > 84) {
        // ASCII STL starts "solid name"; a binary STL may too, so look for "facet".
        const std::string_view text(reinterpret_cast<const char*>(h.data()),
                                    std::min<std::size_t>(h.size(), 512));
        if (text.find("facet") != std::string_view::npos) return Format::Stl;
    }
    // Skip white space for the text formats that may start with it.
    std::size_t i = 0;
    while (i < h.size() && std::isspace(h[i])) ++i;
    const std::string_view rest(reinterpret_cast<const char*>(h.data()) + i,
                                std::min<std::size_t>(h.size() - i, 4096));
    if (rest.starts_with("<?xml") || rest.starts_with("<X3D") || rest.starts_with("<!DOCTYPE X3D"))
        return Format::X3d;
    if (rest.starts_with("{")) {
        if (rest.find("\"asset\"") != std::string_view::npos ||
            rest.find("\"scene") != std::string_view::npos ||
            rest.find("\"meshes\"") != std::string_view::npos ||
            rest.find("\"buffers\"") != std::string_view::npos)
            return Format::Gltf;
    }
    if (rest.starts_with("OFF") || rest.starts_with("COFF") || rest.starts_with("NOFF") ||
        rest.starts_with("STOFF"))
        return Format::Off;
    // OBJ has no magic: the first statement that is not a comment must be an OBJ keyword.
    std::size_t pos = 0;
    while (pos < rest.size()) {
        const std::size_t eol = std::min(rest.find('\n', pos), rest.size());
        std::string_view line = rest.substr(pos, eol - pos);
        while (!line.empty() && std::isspace(static_cast<unsigned char>(line.front())))
            line.remove_prefix(1);
        pos = eol + 1;
        if (line.empty() || line.front() == '#') continue;
        for (const char* kw :
             {"v ", "vn ", "vt ", "f ", "o ", "g ", "s ", "mtllib ", "usemtl ", "v\t", "f\t"})
            if (line.starts_with(kw)) return Format::Obj;
        break;
    }
    return Format::Auto;
}

namespace detail {

std::string name_stem(const std::string& file) {
    if (file == "-") return "";  // standard input has no name
    std::string name = std::filesystem::path(file).filename().string();
    auto ends_with_ci = [&](const char* suffix) {
        const std::size_t n = std::strlen(suffix);
        return name.size() > n &&
               std::equal(
                   name.end() - static_cast<std::ptrdiff_t>(n), name.end(), suffix,
                   [](char a, char b) { return std::tolower(static_cast<unsigned char>(a)) == b; });
    };
    if (ends_with_ci(".gz")) name.resize(name.size() - 3);
    return std::filesystem::path(name).stem().string();
}

}  // namespace detail
}  // namespace meshpost
