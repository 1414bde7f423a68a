// SPDX-License-Identifier: Apache-2.0
// `meshpost render IN... -o out.png|out.jpg`: one shaded panel per input, side by
// side, all with the camera that makes the first input fill its panel (an input
// outside that frame, or far smaller, gets its own, with a note), each with
// an optional label, optionally with wireframe. Base colour textures (PNG, JPEG;
// embedded or beside the input) are sampled with the shapes' texture coordinates,
// through the material's texture transform (glTF KHR_texture_transform, VRML/X3D
// TextureTransform). Only the base colour is drawn: normal, metallic-roughness,
// occlusion and emissive maps are not (render's help says so).
#include <array>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>

#include "cli/cli.h"
#include "cli/inputs.h"
#include "cli/pipeline.h"
#include "cli/quality_cmds.h"
#include "cli/read_files.h"
#include "core/atomic_file.h"
#include "core/math.h"
#include "core/scene_graph.h"

namespace fs = std::filesystem;

namespace meshpost::cli {
namespace {

/// "\\n" (backslash, n) as typed on a command line becomes a line break.
std::string unescape_lines(std::string s) {
    for (std::size_t at = s.find("\\n"); at != std::string::npos; at = s.find("\\n", at))
        s.replace(at, 2, "\n");
    return s;
}

/// One input as the renderer gets it: each triangle shape instance with its world
/// transform applied, and the decoded textures they use.
struct Picture {
    std::vector<std::unique_ptr<Mesh>> meshes;
    std::map<std::int32_t, std::unique_ptr<Image>> textures;  ///< by Scene texture index
    std::vector<RenderPart> parts;
};

// The texture's bytes: embedded, or a file beside the input (no URLs, no data:
// URIs left at this point: the readers decode those into `data`).
Result<std::vector<std::uint8_t>> texture_bytes(const Texture& t, const std::string& input,
                                                const Limits& limits) {
    if (!t.data.empty()) return t.data;
    if (t.uri.empty() || t.uri.find("://") != std::string::npos || input == "-")
        return make_error(ErrorCode::Unsupported, "texture has no data beside the input");
    // The input files' own checks and limit (core/atomic_file.h).
    return detail::read_file(fs::path(input).parent_path() / t.uri, limits.max_input_bytes);
}

const AttributeChannel* texcoords_of(const Mesh& m, std::uint32_t set) {
    const std::string name = "TEXCOORD_" + std::to_string(set);
    const AttributeChannel* first = nullptr;
    for (const AttributeChannel& a : m.attributes) {
        if (a.kind != AttributeKind::TexCoord || a.components < 2) continue;
        if (a.name == name) return &a;
        if (!first) first = &a;
    }
    return set == 0 ? first : nullptr;
}

// A material's texture transform as the renderer applies it. A glTF
// KHR_texture_transform (T * R * S on offset, rotation, scale) works on glTF's
// coordinates, v down from the image's top, while meshes hold v up (the readers flip
// it): F * M * F with F: (u, v) -> (u, 1 - v). A VRML/X3D TextureTransform already
// works on v up.
std::array<float, 9> uv_transform_of(const std::array<float, 9>& m, Format source) {
    if (source != Format::Gltf && source != Format::Glb) return m;
    // Column-major: element (row r, column c) at [3 * c + r].
    constexpr std::array<double, 9> kFlip = {1, 0, 0, 0, -1, 0, 0, 1, 1};
    auto mul = [](const std::array<double, 9>& a, const std::array<double, 9>& b) {
        std::array<double, 9> p{};
        for (int c = 0; c < 3; ++c)
            for (int r = 0; r < 3; ++r)
                for (int k = 0; k < 3; ++k) p[3 * c + r] += a[3 * k + r] * b[3 * c + k];
        return p;
    };
    std::array<double, 9> md{};
    for (int i = 0; i < 9; ++i) md[i] = m[i];
    const std::array<double, 9> f = mul(mul(kFlip, md), kFlip);
    std::array<float, 9> out{};
    for (int i = 0; i < 9; ++i) out[i] = static_cast<float>(f[i]);
    return out;
}

// KHR_texture_transform's texCoord overrides the texture slot's (the extension's
// text: "Overrides the textureInfo texCoord value if supplied"). The decoded
// Material keeps the slot's; the glTF reader carries the document's material JSON
// in extras_json ("meshpost_gltf_material"), which has the extension's.
std::optional<std::uint32_t> transform_texcoord(const Material& m) {
    if (m.extras_json.empty()) return std::nullopt;
    const auto j = nlohmann::json::parse(m.extras_json, nullptr, /*allow_exceptions=*/false);
    const nlohmann::json::json_pointer at(
        "/meshpost_gltf_material/material/pbrMetallicRoughness/baseColorTexture/extensions/"
        "KHR_texture_transform/texCoord");
    if (!j.is_object() || !j.contains(at) || !j[at].is_number_unsigned()) return std::nullopt;
    const auto set = j[at].get<std::uint64_t>();
    if (set > 0xffff) return std::nullopt;
    return static_cast<std::uint32_t>(set);
}

Result<Picture> read_picture(const std::string& input, const ReadOptions& read) {
    Result<Decoded> decoded = read_input(input, read);
    if (!decoded) {
        Error e = std::move(decoded).error();
        reword_for_command(e, "render");
        return e;
    }
    const Scene& scene = decoded->scene;
    if (auto st = detail::check_graph(scene); !st) {
        Error e = std::move(st).error();
        e.where.file = input;
        return e;
    }
    const detail::InstanceCount count = detail::count_instances(scene);
    if (count.faces > detail::kMaxFlattenedFaces)
        return make_error(ErrorCode::LimitExceeded,
                          "the scene's instances have " + std::to_string(count.faces) +
                              " faces, over render's limit of " +
                              std::to_string(detail::kMaxFlattenedFaces),
                          SourceLocation{.file = input});
    Picture pic;
    // Decoded textures: at most 8192 x 8192 each and 64M pixels together (192 MB).
    constexpr std::uint64_t kTexturePixels = 64ull << 20;
    std::uint64_t texture_pixels = 0;
    detail::for_each_instance(scene, [&](std::uint32_t s, const detail::Mat4& w) {
        const Shape& shape = scene.shapes[s];
        if (shape.mode != PrimitiveMode::Triangles || shape.mesh.face_count() == 0) return;
        auto m = std::make_unique<Mesh>(shape.mesh);
        for (Vec3f& p : m->positions) p = detail::to_f(detail::apply_point(w, detail::to_d(p)));
        RenderPart part;
        part.mesh = m.get();
        if (shape.material >= 0 && std::size_t(shape.material) < scene.materials.size()) {
            const Material& mat = scene.materials[std::size_t(shape.material)];
            const std::int32_t t = mat.base_color_texture;
            if (t >= 0 && std::size_t(t) < scene.textures.size()) {
                if (!pic.textures.count(t)) {
                    const Texture& tex = scene.textures[std::size_t(t)];
                    auto bytes = texture_bytes(tex, input, read.limits);
                    auto image = bytes ? decode_image(*bytes) : Result<Image>(bytes.error());
                    if (image) {
                        texture_pixels += std::uint64_t{image->width} * image->height;
                        if (texture_pixels > kTexturePixels)
                            image =
                                make_error(ErrorCode::LimitExceeded,
                                           "the textures have over " +
                                               std::to_string(kTexturePixels) + " pixels together");
                    }
                    if (image) {
                        pic.textures[t] = std::make_unique<Image>(std::move(image).value());
                    } else {
                        std::cerr << input << ": warning: texture "
                                  << (tex.uri.empty() ? "#" + std::to_string(t) : tex.uri)
                                  << " not drawn: " << image.error().message << "\n";
                        pic.textures[t] = nullptr;
                    }
                }
                const AttributeChannel* uv =
                    texcoords_of(*m, transform_texcoord(mat).value_or(mat.base_color_texcoord));
                if (pic.textures[t] && uv) {
                    part.texture = pic.textures[t].get();
                    part.texcoords = uv;
                    if (mat.texture_transform)
                        part.uv_transform =
                            uv_transform_of(*mat.texture_transform, scene.source_format);
                    part.repeat_s = scene.textures[std::size_t(t)].repeat_s;
                    part.repeat_t = scene.textures[std::size_t(t)].repeat_t;
                }
            }
        }
        pic.parts.push_back(part);
        pic.meshes.push_back(std::move(m));
    });
    if (pic.parts.empty())
        return make_error(ErrorCode::Unsupported,
                          "no triangles in the file (render draws triangles and there are none)",
                          SourceLocation{.file = input});
    return pic;
}

}  // namespace

int run_render(const RenderArgs& args) {
    if (!args.labels.empty() && args.labels.size() != args.inputs.size()) {
        std::cerr << "meshpost: error: " << args.labels.size() << " --label for "
                  << args.inputs.size() << (args.inputs.size() == 1 ? " input" : " inputs")
                  << " (give one per input, or none)\n";
        return kExitUsage;
    }
    {
        // Before any work: the picture format from the output's name.
        std::string ext = fs::path(args.output).extension().string();
        for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
        if (ext != ".png" && ext != ".jpg" && ext != ".jpeg") {
            std::cerr << "meshpost: error: " << args.output
                      << ": cannot tell the picture format from the extension (known: .png, "
                         ".jpg, .jpeg)\n";
            return kExitUsage;
        }
        if (ext != ".png" && !image_format_supported("jpeg")) {
            std::cerr << "meshpost: error: " << args.output
                      << ": this build writes no JPEG (no libjpeg): give a .png name\n";
            return kExitUsage;
        }
    }
    {
        // The picture must not replace an input, nor a texture or buffer one reads.
        std::vector<InputFile> in;
        for (const std::string& p : args.inputs) in.push_back(InputFile{p, p, {}});
        const ReadFiles read = ReadFiles::of(in, "", "an input");
        if (const std::string* what = read.find(args.output)) {
            std::cerr << "meshpost: error: " << args.output << " is " << *what
                      << "; writing the picture would replace it: give another -o\n";
            return kExitUsage;
        }
    }
    RenderOptions ro = args.render;
    std::vector<Image> panels;
    for (std::size_t i = 0; i < args.inputs.size(); ++i) {
        auto pic = read_picture(args.inputs[i], args.read);
        if (!pic) {
            std::cerr << "meshpost: " << pic.error().to_string() << "\n";
            return exit_code_for(pic.error(), false);
        }
        // One camera for all panels (the first input's frame), so that versions of
        // one model compare at one scale; an input that would fall (mostly) outside
        // that frame, or be under a quarter of its size, is framed on its own, with
        // a note (before, it gave a blank or tiny panel and no word).
        RenderOptions panel = ro;
        if (i == 0 && !ro.frame) {
            ro.frame = fit_frame(pic->parts, ro);
            panel = ro;
        } else if (i > 0 && !args.render.frame) {
            const RenderFrame own = fit_frame(pic->parts, args.render);
            const RenderFrame& shared = *ro.frame;
            double d2 = 0;
            for (int k = 0; k < 3; ++k)
                d2 += (own.centre[k] - shared.centre[k]) * (own.centre[k] - shared.centre[k]);
            const bool inside = std::sqrt(d2) + own.radius <= 1.25 * shared.radius;
            if (!inside || own.radius < 0.25 * shared.radius) {
                panel.frame = own;
                std::cerr << "meshpost: " << args.inputs[i] << ": note: framed on its own ("
                          << (inside ? "under a quarter of the size of " : "outside the frame of ")
                          << args.inputs[0] << "): this panel is not at the others' scale\n";
            }
        }
        auto image = render(pic->parts, panel);
        if (!image) {
            Error e = std::move(image).error();
            e.where.file = args.inputs[i];
            std::cerr << "meshpost: " << e.to_string() << "\n";
            return exit_code_for(e, false);
        }
        const std::uint32_t scale = ro.width >= 500 ? 3 : ro.width >= 200 ? 2 : 1;
        panels.push_back(args.labels.empty()
                             ? std::move(image).value()
                             : with_caption(*image, unescape_lines(args.labels[i]), scale));
    }
    Image out = panels.size() == 1 ? std::move(panels[0]) : side_by_side(panels);
    if (!args.title.empty())
        out = with_caption(out, unescape_lines(args.title), ro.width >= 500 ? 3 : 2);
    const Status s = write_image(out, args.output);
    if (!s) {
        std::cerr << "meshpost: " << s.error().to_string() << "\n";
        return exit_code_for(s.error(), true);
    }
    return kExitOk;
}

}  // namespace meshpost::cli
