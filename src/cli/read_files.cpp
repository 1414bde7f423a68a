// SPDX-License-Identifier: Apache-2.0
#include "cli/read_files.h"

#include <sys/stat.h>

#include <algorithm>
#include <cctype>
#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <vector>

#include "cli/formats.h"
#include "core/atomic_file.h"
#include "io/formats.h"
#include "io/gltf/gltf_uri.h"
#include "meshpost/io.h"

namespace fs = std::filesystem;

namespace meshpost::cli {
namespace {

// URIs resolve as the glTF reader resolves them (io/gltf/gltf_uri.h).
using detail::is_safe_relative;
using detail::percent_decode;

// The JSON of a .gltf, or of a .glb's JSON chunk; "" when it is neither.
// The JSON of a GLB or .gltf held in memory (an inflated .gltf.gz / .glb.gz).
std::string gltf_json_of(const std::vector<std::uint8_t>& b) {
    if (b.size() >= 20 && std::memcmp(b.data(), "glTF", 4) == 0) {
        std::uint32_t length = 0;
        std::memcpy(&length, b.data() + 12, 4);
        if (std::memcmp(b.data() + 16, "JSON", 4) != 0 || length > b.size() - 20) return {};
        return std::string(reinterpret_cast<const char*>(b.data()) + 20, length);
    }
    return std::string(b.begin(), b.end());
}

std::string gltf_json(const std::string& path) {
    constexpr std::uint64_t kMaxJson = std::uint64_t{1} << 30;
    std::ifstream in(path, std::ios::binary);
    if (!in) return {};
    char head[20] = {};
    in.read(head, sizeof head);
    const auto got = static_cast<std::size_t>(in.gcount());
    if (got >= 2 && static_cast<unsigned char>(head[0]) == 0x1f &&
        static_cast<unsigned char>(head[1]) == 0x8b) {
        // Gzip (a.gltf.gz): its buffers and images are files the run reads too.
        auto packed = detail::read_file(path, kMaxJson);
        if (!packed) return {};
        const ReadOptions ro;
        Diagnostics ignored;
        const detail::ReadContext ctx{path, {}, &ro, &ignored};
        auto raw = detail::gunzip(*packed, kMaxJson, ctx);
        return raw ? gltf_json_of(*raw) : std::string();
    }
    if (got == sizeof head && std::memcmp(head, "glTF", 4) == 0) {
        std::uint32_t length = 0;
        std::memcpy(&length, head + 12, 4);
        if (std::memcmp(head + 16, "JSON", 4) != 0 || length > kMaxJson) return {};
        std::string json(length, '\0');
        in.read(json.data(), length);
        return static_cast<std::uint32_t>(in.gcount()) == length ? json : std::string();
    }
    std::error_code ec;
    const auto size = fs::file_size(path, ec);
    if (ec || size > kMaxJson) return {};
    std::string json(head, got);
    json.resize(size);
    if (size > got) in.read(json.data() + got, static_cast<std::streamsize>(size - got));
    return json;
}

std::string image_extension(const std::string& mime) {
    return mime == "image/jpeg"                  ? ".jpg"
           : mime == "image/png" || mime.empty() ? ".png"
           : mime == "image/webp"                ? ".webp"
                                                 : ".bin";
}

}  // namespace

std::vector<ExternalFile> gltf_external_files(const std::string& path) {
    std::vector<ExternalFile> out;
    const std::string text = gltf_json(path);
    if (text.empty()) return out;
    const auto j = nlohmann::json::parse(text, nullptr, /*allow_exceptions=*/false);
    if (!j.is_object()) return out;
    std::set<std::string> seen;
    for (const char* key : {"buffers", "images"}) {
        const auto list = j.find(key);
        if (list == j.end() || !list->is_array()) continue;
        for (const auto& item : *list) {
            if (!item.is_object()) continue;
            const auto uri = item.find("uri");
            if (uri == item.end() || !uri->is_string()) continue;
            const std::string name = uri->get<std::string>();
            if (name.starts_with("data:")) continue;
            const std::string rel = percent_decode(name);
            if (!is_safe_relative(rel)) continue;
            const std::string file = (fs::path(path).parent_path() / rel).string();
            if (seen.insert(fs::path(file).lexically_normal().string()).second)
                out.push_back({file, name, std::strcmp(key, "images") == 0});
        }
    }
    return out;
}

ReadFiles ReadFiles::of(const std::vector<InputFile>& inputs, const std::string& input_format,
                        const std::string& an_input) {
    ReadFiles read;
    const Format given = parse_format(input_format);
    for (const InputFile& in : inputs) {
        if (in.path == "-") continue;
        read.add(in.path, an_input);
        const Format f = given != Format::Auto ? given : format_from_extension(in.path);
        if (f != Format::Gltf && f != Format::Glb && f != Format::Auto) continue;
        for (const ExternalFile& e : gltf_external_files(in.path))
            read.add(e.path, std::string(e.image ? "the image '" : "the buffer '") + e.uri +
                                 "' of the input " + in.path);
    }
    return read;
}

void ReadFiles::add(const std::string& path, std::string what) {
    struct stat st {};
    if (::stat(path.c_str(), &st) != 0) return;
    files_.emplace(std::make_pair(st.st_dev, st.st_ino), std::move(what));
}

const std::string* ReadFiles::find(const std::string& path) const {
    struct stat st {};
    if (files_.empty() || ::stat(path.c_str(), &st) != 0) return nullptr;
    const auto it = files_.find({st.st_dev, st.st_ino});
    return it == files_.end() ? nullptr : &it->second;
}

std::vector<std::string> side_files(const std::string& output, Format format, const Scene* scene) {
    if (format != Format::Gltf || output == "-") return {};
    const fs::path out = detail::followed_links(output);  // where write_scene puts them
    const std::string stem = fs::path(out.filename()).stem().string();
    const std::string base = stem.empty() || stem == "-" ? std::string("scene") : stem;
    std::vector<std::string> names{base + ".bin"};
    if (scene) {
        std::set<std::string> extensions;
        std::set<std::string> plain_names{out.filename().string(), base + ".bin"};
        std::size_t images = 0;
        bool numbered = false;  // an image not named after its own file
        for (const Texture& t : scene->textures) {
            if (t.data.empty()) continue;  // not written
            ++images;
            extensions.insert(image_extension(t.mime_type));
            const std::string name = detail::prefixed_image_name(t.uri, base);
            if (!name.empty() && plain_names.insert(name).second)
                names.push_back(name);
            else
                numbered = true;
        }
        // Numbered names only when one is needed (a name not plain, or taken); one
        // taken already moves an image on to the next free number: with n images,
        // below 2n + 2 (the main file, the .bin and the n - 1 others).
        for (std::size_t k = 0; numbered && k < 2 * images + 2; ++k)
            for (const std::string& ext : extensions)
                names.push_back(base + "_image" + std::to_string(k) + ext);
    }
    for (std::string& n : names) n = (out.parent_path() / n).string();
    return names;
}

std::string side_file_clash(const std::vector<std::string>& files, const std::string& output,
                            const ReadFiles& read) {
    for (const std::string& f : files)
        if (const std::string* what = read.find(f))
            return f + ", which the output " + output + " writes beside it, is " + *what;
    return {};
}

}  // namespace meshpost::cli
