// SPDX-License-Identifier: Apache-2.0
// Software rasterizer and PNG encoder (see render.h).
//
// Half-space (edge function) rasterization of each triangle over its pixel
// bounding box with pixel centres at +0.5, a float z-buffer, Lambert shading
// (see below). The wireframe is decided per fragment: a covered
// pixel within wire_width/2 of one of its triangle's edges (edge function divided
// by the edge's length = distance in pixels) takes the wire colour, so hidden
// edges stay hidden without a second pass. Shading: per-pixel interpolated
// per-corner normals (smooth, with a crease angle) or face normals (flat), lit by
// a key light above left of the camera, a fill light at the camera and a
// Blinn-Phong highlight, so that the faces of a box get three different shades.
#include "meshpost/experiment/render.h"

#include <zlib.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <csetjmp>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <string>
#if MESHPOST_HAVE_PNG
#include <png.h>
#endif
#if MESHPOST_HAVE_JPEG
#include <jpeglib.h>
#endif

#include "core/atomic_file.h"
#include "core/channel.h"
#include "core/math.h"

namespace meshpost {
namespace {

// core/math.h's vector; dot, cross and norm are its own.
using V3 = detail::Vec3d;
using detail::cross;
using detail::dot;
using detail::norm;
V3 sub(V3 a, V3 b) { return a - b; }
V3 scale(V3 a, double s) { return a * s; }
V3 add(V3 a, V3 b) { return a + b; }
constexpr double kPi = 3.14159265358979323846;

void put_u32(std::vector<std::uint8_t>& out, std::uint32_t v) {
    for (int s = 24; s >= 0; s -= 8) out.push_back(static_cast<std::uint8_t>(v >> s));
}

void put_chunk(std::vector<std::uint8_t>& out, const char (&type)[5],
               std::span<const std::uint8_t> data) {
    put_u32(out, static_cast<std::uint32_t>(data.size()));
    const std::size_t start = out.size();
    out.insert(out.end(), type, type + 4);
    out.insert(out.end(), data.begin(), data.end());
    const auto crc = crc32(0L, out.data() + start, static_cast<uInt>(out.size() - start));
    put_u32(out, static_cast<std::uint32_t>(crc));
}

}  // namespace

RenderFrame frame_of(const Mesh& mesh) noexcept {
    const Bounds b = bounds(mesh.positions);
    return {{0.5 * (double(b.min.x) + b.max.x), 0.5 * (double(b.min.y) + b.max.y),
             0.5 * (double(b.min.z) + b.max.z)},
            std::max(0.5 * b.diagonal(), 1e-30)};
}

namespace {

struct Camera {
    V3 view, right, up;
};

Result<Camera> camera_of(const RenderOptions& o) {
    V3 view{o.view[0], o.view[1], o.view[2]};
    if (!(norm(view) > 0))
        return make_error(ErrorCode::Usage, "render: the view direction is zero");
    view = scale(view, 1 / norm(view));
    V3 right = cross({o.up[0], o.up[1], o.up[2]}, view);
    if (!(norm(right) > 1e-9 * norm({o.up[0], o.up[1], o.up[2]})))
        return make_error(ErrorCode::Usage, "render: the view direction is parallel to up");
    right = scale(right, 1 / norm(right));
    return Camera{view, right, cross(view, right)};
}

// The texel at (u, v), v up; wrapped or clamped per axis.
std::array<std::uint8_t, 3> sample(const Image& im, double u, double v, bool rs, bool rt) {
    auto coord = [](double t, std::uint32_t n, bool repeat) {
        if (!std::isfinite(t)) t = 0;
        if (repeat) t -= std::floor(t);
        const double x = std::clamp(t * n, 0.0, double(n) - 1);
        return static_cast<std::uint32_t>(x);
    };
    return im.pixel(coord(u, im.width, rs), coord(1 - v, im.height, rt));
}

}  // namespace

RenderFrame fit_frame(std::span<const RenderPart> parts, const RenderOptions& o) {
    const auto cam = camera_of(o);
    RenderFrame fallback;
    bool any = false;
    double lo[3] = {0, 0, 0}, hi[3] = {0, 0, 0};
    for (const RenderPart& p : parts) {
        if (p.mesh == nullptr) continue;
        if (!any && !p.mesh->positions.empty()) fallback = frame_of(*p.mesh);
        if (!cam) continue;
        for (const Vec3f& q : p.mesh->positions) {
            const V3 x{q.x, q.y, q.z};
            const double c[3] = {dot(x, cam->right), dot(x, cam->up), dot(x, cam->view)};
            if (!std::isfinite(c[0] + c[1] + c[2])) continue;
            for (int k = 0; k < 3; ++k) {
                lo[k] = any ? std::min(lo[k], c[k]) : c[k];
                hi[k] = any ? std::max(hi[k], c[k]) : c[k];
            }
            any = true;
        }
    }
    if (!any || o.width == 0 || o.height == 0) return fallback;
    const double mid[3] = {0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1]), 0.5 * (lo[2] + hi[2])};
    const V3 centre =
        add(add(scale(cam->right, mid[0]), scale(cam->up, mid[1])), scale(cam->view, mid[2]));
    const double side = std::min(o.width, o.height);
    const double radius = std::max(
        {0.5 * (hi[0] - lo[0]) * side / o.width, 0.5 * (hi[1] - lo[1]) * side / o.height, 1e-30});
    return {{centre.x, centre.y, centre.z}, radius};
}

Result<Image> render(const Mesh& mesh, const RenderOptions& o) {
    const RenderPart part{&mesh, o.surface, nullptr, nullptr, true, true, std::nullopt};
    return render(std::span<const RenderPart>(&part, 1), o);
}

Result<Image> render(std::span<const RenderPart> parts, const RenderOptions& o) {
    if (o.width == 0 || o.height == 0 || o.width > 16384 || o.height > 16384)
        return make_error(ErrorCode::Usage, "render: image size must be 1..16384 pixels per side");
    for (const RenderPart& p : parts) {
        if (p.mesh == nullptr) continue;
        MESHPOST_TRY(validate(*p.mesh));
        if (p.texcoords == nullptr) continue;
        bool own = false;
        for (const AttributeChannel& a : p.mesh->attributes) own = own || &a == p.texcoords;
        if (!own || p.texcoords->components < 2)
            return make_error(ErrorCode::InvalidMesh,
                              "render: texture coordinates that are not the mesh's, or not 2D");
    }
    MESHPOST_ASSIGN_OR_RETURN(const Camera cam, camera_of(o));
    const V3 view = cam.view, right = cam.right, up = cam.up;
    // Key light in world space; the half vector for the highlight (Blinn-Phong).
    V3 key = add(add(scale(right, o.light[0]), scale(up, o.light[1])), scale(view, o.light[2]));
    key = norm(key) > 0 ? scale(key, 1 / norm(key)) : view;
    V3 half = add(key, view);
    half = norm(half) > 0 ? scale(half, 1 / norm(half)) : view;

    Image img;
    img.width = o.width;
    img.height = o.height;
    img.rgb.resize(std::size_t{o.width} * o.height * 3);
    for (std::size_t i = 0; i < img.rgb.size(); i += 3)
        std::copy(o.background.begin(), o.background.end(),
                  img.rgb.begin() + static_cast<std::ptrdiff_t>(i));

    RenderFrame frame;
    if (o.frame) {
        frame = *o.frame;
    } else {
        // The bounding sphere of all parts' boxes.
        Mesh all;
        for (const RenderPart& p : parts)
            if (p.mesh != nullptr)
                all.positions.insert(all.positions.end(), p.mesh->positions.begin(),
                                     p.mesh->positions.end());
        if (all.positions.empty()) return img;
        frame = frame_of(all);
    }
    const V3 centre{frame.centre[0], frame.centre[1], frame.centre[2]};
    const double radius = std::max(frame.radius, 1e-30);
    const double px_per_unit =
        0.5 * std::min(o.width, o.height) * (1 - 2 * std::clamp(o.margin, 0.0, 0.45)) / radius;
    std::vector<float> depth(std::size_t{o.width} * o.height,
                             -std::numeric_limits<float>::infinity());
    const double half_wire = 0.5 * o.wire_width;
    auto shade_of = [&](V3 n, const std::array<std::uint8_t, 3>& surface) {
        if (dot(n, view) < 0) n = scale(n, -1);  // both sides lit
        const double diffuse =
            0.2 + 0.55 * std::max(0.0, dot(n, key)) + 0.3 * std::max(0.0, dot(n, view));
        const double spec = 0.22 * std::pow(std::max(0.0, dot(n, half)), 48);
        std::array<std::uint8_t, 3> c;
        for (int k = 0; k < 3; ++k)
            c[k] = static_cast<std::uint8_t>(
                std::clamp(std::lround(surface[k] * diffuse + 255 * spec), 0L, 255L));
        return c;
    };

    for (const RenderPart& part : parts) {
        if (part.mesh == nullptr) continue;
        const Mesh& mesh = *part.mesh;
        std::vector<double> sx(mesh.vertex_count()), sy(mesh.vertex_count()),
            sz(mesh.vertex_count());
        for (std::size_t v = 0; v < mesh.vertex_count(); ++v) {
            const Vec3f& p = mesh.positions[v];
            const V3 d = sub({p.x, p.y, p.z}, centre);
            sx[v] = 0.5 * o.width + dot(d, right) * px_per_unit;
            sy[v] = 0.5 * o.height - dot(d, up) * px_per_unit;
            sz[v] = dot(d, view);  // larger = nearer the camera
        }
        // Per-corner shading normals from the geometry (the file's own normals are
        // not used, so that every panel of a comparison is shaded by the same rule).
        std::vector<float> corner_normals;
        if (o.smooth) {
            Mesh shading;
            shading.positions = mesh.positions;
            shading.indices = mesh.indices;
            AttributeChannel n;
            n.name = "NORMAL";
            n.kind = AttributeKind::Normal;
            n.binding = Binding::PerCorner;
            shading.attributes.push_back(std::move(n));
            recompute_normals(shading, static_cast<float>(o.crease_angle_deg * kPi / 180));
            corner_normals = std::move(shading.attributes[0].values);
        }
        const Image* texture =
            part.texture != nullptr && part.texcoords != nullptr && part.texture->width > 0 &&
                    part.texture->height > 0 &&
                    part.texture->rgb.size() ==
                        std::size_t{part.texture->width} * part.texture->height * 3
                ? part.texture
                : nullptr;
        for (std::size_t f = 0; f < mesh.face_count(); ++f) {
            const auto [i0, i1, i2] = mesh.face(f);
            const Vec3f &p0 = mesh.positions[i0], &p1 = mesh.positions[i1],
                        &p2 = mesh.positions[i2];
            const V3 n = cross(sub({p1.x, p1.y, p1.z}, {p0.x, p0.y, p0.z}),
                               sub({p2.x, p2.y, p2.z}, {p0.x, p0.y, p0.z}));
            const double nl = norm(n);
            if (!(nl > 0)) continue;
            const V3 face_normal = scale(n, 1 / nl);
            V3 cn[3] = {{0, 0, 0}, {0, 0, 0}, {0, 0, 0}};
            if (o.smooth)
                for (int k = 0; k < 3; ++k) {
                    const float* v = &corner_normals[9 * f + 3 * std::size_t(k)];
                    cn[k] = {v[0], v[1], v[2]};
                }
            double uv[3][2] = {{0, 0}, {0, 0}, {0, 0}};
            if (texture)
                for (int k = 0; k < 3; ++k) {
                    const std::size_t vi =
                        detail::value_index(mesh, *part.texcoords, 3 * f + std::size_t(k));
                    const float* t = &part.texcoords->values[vi * part.texcoords->components];
                    uv[k][0] = t[0];
                    uv[k][1] = t[1];
                    if (part.uv_transform) {  // affine: per corner, then interpolated
                        const auto& m = *part.uv_transform;
                        uv[k][0] = double(m[0]) * t[0] + double(m[3]) * t[1] + m[6];
                        uv[k][1] = double(m[1]) * t[0] + double(m[4]) * t[1] + m[7];
                    }
                }
            const std::array<std::uint8_t, 3> flat =
                texture ? std::array<std::uint8_t, 3>{} : shade_of(face_normal, part.surface);

            const double x0 = sx[i0], y0 = sy[i0], x1 = sx[i1], y1 = sy[i1], x2 = sx[i2],
                         y2 = sy[i2];
            const double area = (x1 - x0) * (y2 - y0) - (y1 - y0) * (x2 - x0);
            if (area == 0) continue;  // seen edge-on
            const double len0 = std::hypot(x2 - x1, y2 - y1), len1 = std::hypot(x0 - x2, y0 - y2),
                         len2 = std::hypot(x1 - x0, y1 - y0);
            // Clamped before the conversion so that no value can overflow a long.
            const double wmax = double(o.width) - 1, hmax = double(o.height) - 1;
            const auto lo_x =
                static_cast<long>(std::clamp(std::floor(std::min({x0, x1, x2})), 0.0, wmax));
            const auto hi_x =
                static_cast<long>(std::clamp(std::ceil(std::max({x0, x1, x2})), 0.0, wmax));
            const auto lo_y =
                static_cast<long>(std::clamp(std::floor(std::min({y0, y1, y2})), 0.0, hmax));
            const auto hi_y =
                static_cast<long>(std::clamp(std::ceil(std::max({y0, y1, y2})), 0.0, hmax));
            for (long y = lo_y; y <= hi_y; ++y) {
                const double py = y + 0.5;
                for (long x = lo_x; x <= hi_x; ++x) {
                    const double px = x + 0.5;
                    // Edge functions with the sign of the area: all >= 0 inside.
                    const double w0 = ((x2 - x1) * (py - y1) - (y2 - y1) * (px - x1)) / area;
                    const double w1 = ((x0 - x2) * (py - y2) - (y0 - y2) * (px - x2)) / area;
                    const double w2 = 1 - w0 - w1;
                    if (w0 < 0 || w1 < 0 || w2 < 0) continue;
                    const auto z = static_cast<float>(w0 * sz[i0] + w1 * sz[i1] + w2 * sz[i2]);
                    const std::size_t pi =
                        static_cast<std::size_t>(y) * o.width + static_cast<std::size_t>(x);
                    if (z <= depth[pi]) continue;
                    depth[pi] = z;
                    bool on_wire = false;
                    if (o.wireframe) {
                        const double a = std::abs(area);
                        on_wire = w0 * a / len0 < half_wire || w1 * a / len1 < half_wire ||
                                  w2 * a / len2 < half_wire;
                    }
                    std::array<std::uint8_t, 3> c = flat;
                    if (on_wire) {
                        c = o.wire;
                    } else {
                        V3 ni = face_normal;
                        if (o.smooth) {
                            const V3 s =
                                add(add(scale(cn[0], w0), scale(cn[1], w1)), scale(cn[2], w2));
                            if (norm(s) > 0) ni = scale(s, 1 / norm(s));
                        }
                        if (texture)
                            c = shade_of(
                                ni, sample(*texture, w0 * uv[0][0] + w1 * uv[1][0] + w2 * uv[2][0],
                                           w0 * uv[0][1] + w1 * uv[1][1] + w2 * uv[2][1],
                                           part.repeat_s, part.repeat_t));
                        else if (o.smooth)
                            c = shade_of(ni, part.surface);
                    }
                    std::copy(c.begin(), c.end(),
                              img.rgb.begin() + static_cast<std::ptrdiff_t>(3 * pi));
                }
            }
        }
    }
    return img;
}

Image side_by_side(std::span<const Image> images, std::uint32_t gap,
                   std::array<std::uint8_t, 3> background) {
    Image out;
    for (std::size_t i = 0; i < images.size(); ++i) {
        out.width += images[i].width + (i ? gap : 0);
        out.height = std::max(out.height, images[i].height);
    }
    out.rgb.resize(std::size_t{out.width} * out.height * 3);
    for (std::size_t i = 0; i < out.rgb.size(); i += 3)
        std::copy(background.begin(), background.end(),
                  out.rgb.begin() + static_cast<std::ptrdiff_t>(i));
    std::uint32_t x0 = 0;
    for (const Image& im : images) {
        for (std::uint32_t y = 0; y < im.height; ++y)
            std::copy_n(im.rgb.begin() + static_cast<std::ptrdiff_t>(std::size_t{y} * im.width * 3),
                        std::size_t{im.width} * 3,
                        out.rgb.begin() +
                            static_cast<std::ptrdiff_t>((std::size_t{y} * out.width + x0) * 3));
        x0 += im.width + gap;
    }
    return out;
}

Result<std::vector<std::uint8_t>> encode_png(const Image& image) {
    if (image.width == 0 || image.height == 0 ||
        image.rgb.size() != std::size_t{image.width} * image.height * 3)
        return make_error(ErrorCode::Usage, "encode_png: image size and pixel buffer disagree");
    const std::size_t row = std::size_t{image.width} * 3;
    std::vector<std::uint8_t> raw;
    raw.reserve((row + 1) * image.height);
    for (std::uint32_t y = 0; y < image.height; ++y) {
        raw.push_back(0);  // filter type None
        raw.insert(raw.end(), image.rgb.begin() + static_cast<std::ptrdiff_t>(y * row),
                   image.rgb.begin() + static_cast<std::ptrdiff_t>((y + 1) * row));
    }
    uLongf zlen = compressBound(static_cast<uLong>(raw.size()));
    std::vector<std::uint8_t> z(zlen);
    if (compress2(z.data(), &zlen, raw.data(), static_cast<uLong>(raw.size()), 6) != Z_OK)
        return make_error(ErrorCode::Internal, "encode_png: zlib compress2 failed");
    z.resize(zlen);

    std::vector<std::uint8_t> out{0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
    std::vector<std::uint8_t> ihdr;
    put_u32(ihdr, image.width);
    put_u32(ihdr, image.height);
    ihdr.insert(ihdr.end(), {8, 2, 0, 0, 0});  // 8 bits, RGB, deflate, filter 0, no interlace
    put_chunk(out, "IHDR", ihdr);
    put_chunk(out, "IDAT", z);
    put_chunk(out, "IEND", {});
    return out;
}

Status write_png(const Image& image, const std::filesystem::path& file) {
    MESHPOST_ASSIGN_OR_RETURN(const auto bytes, encode_png(image));
    const detail::PendingFile pending{file, bytes};
    return detail::write_files_atomically(std::span(&pending, 1));
}

namespace {

#if MESHPOST_HAVE_JPEG
// libjpeg reports errors through error_exit, which must not return: it jumps back
// to the setjmp of the call in progress. Only trivially destructible locals live
// between the setjmp and the jumps (the Image is the caller's).
struct JpegError {
    jpeg_error_mgr mgr;
    std::jmp_buf jump;
    char message[JMSG_LENGTH_MAX];
};

extern "C" void jpeg_fail(j_common_ptr c) {
    auto* e = reinterpret_cast<JpegError*>(c->err);
    (*c->err->format_message)(c, e->message);
    std::longjmp(e->jump, 1);
}

extern "C" void jpeg_quiet(j_common_ptr /*c*/, int /*level*/) {}

// 0 ok, 1 libjpeg error (message), 2 too large.
int jpeg_decode(const std::uint8_t* data, std::size_t size, std::uint32_t max_side, Image* out,
                JpegError* err) {
    jpeg_decompress_struct cinfo{};
    cinfo.err = jpeg_std_error(&err->mgr);
    err->mgr.error_exit = jpeg_fail;
    err->mgr.emit_message = jpeg_quiet;
    if (setjmp(err->jump)) {
        jpeg_destroy_decompress(&cinfo);
        return 1;
    }
    jpeg_create_decompress(&cinfo);
    jpeg_mem_src(&cinfo, data, static_cast<unsigned long>(size));
    jpeg_read_header(&cinfo, TRUE);
    if (cinfo.image_width == 0 || cinfo.image_height == 0 || cinfo.image_width > max_side ||
        cinfo.image_height > max_side) {
        out->width = cinfo.image_width;
        out->height = cinfo.image_height;
        jpeg_destroy_decompress(&cinfo);
        return 2;
    }
    cinfo.out_color_space = JCS_RGB;
    jpeg_start_decompress(&cinfo);
    out->width = cinfo.output_width;
    out->height = cinfo.output_height;
    out->rgb.assign(std::size_t{out->width} * out->height * 3, 0);
    while (cinfo.output_scanline < cinfo.output_height) {
        JSAMPROW row = out->rgb.data() + std::size_t{cinfo.output_scanline} * out->width * 3;
        jpeg_read_scanlines(&cinfo, &row, 1);
    }
    jpeg_finish_decompress(&cinfo);
    jpeg_destroy_decompress(&cinfo);
    return 0;
}

int jpeg_encode(const Image& image, int quality, unsigned char** buffer, unsigned long* size,
                JpegError* err) {
    jpeg_compress_struct cinfo{};
    cinfo.err = jpeg_std_error(&err->mgr);
    err->mgr.error_exit = jpeg_fail;
    err->mgr.emit_message = jpeg_quiet;
    if (setjmp(err->jump)) {
        jpeg_destroy_compress(&cinfo);
        return 1;
    }
    jpeg_create_compress(&cinfo);
    jpeg_mem_dest(&cinfo, buffer, size);
    cinfo.image_width = image.width;
    cinfo.image_height = image.height;
    cinfo.input_components = 3;
    cinfo.in_color_space = JCS_RGB;
    jpeg_set_defaults(&cinfo);
    jpeg_set_quality(&cinfo, quality, TRUE);
    jpeg_start_compress(&cinfo, TRUE);
    while (cinfo.next_scanline < cinfo.image_height) {
        // libjpeg does not write through the row pointer.
        auto* row = const_cast<JSAMPLE*>(image.rgb.data() +
                                         std::size_t{cinfo.next_scanline} * image.width * 3);
        jpeg_write_scanlines(&cinfo, &row, 1);
    }
    jpeg_finish_compress(&cinfo);
    jpeg_destroy_compress(&cinfo);
    return 0;
}
#endif

std::string lower_extension(const std::filesystem::path& file) {
    std::string ext = file.extension().string();
    for (char& ch : ext) ch = static_cast<char>(std::tolower(static_cast<unsigned char>(ch)));
    return ext;
}

}  // namespace

bool image_format_supported(std::string_view name) noexcept {
    if (name == "png") return MESHPOST_HAVE_PNG != 0;
    if (name == "jpeg") return MESHPOST_HAVE_JPEG != 0;
    return false;
}

Result<Image> decode_image(std::span<const std::uint8_t> bytes, std::uint32_t max_side) {
    static constexpr std::uint8_t kPng[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
    const bool png = bytes.size() >= 8 && std::equal(kPng, kPng + 8, bytes.begin());
    const bool jpeg = bytes.size() >= 3 && bytes[0] == 0xff && bytes[1] == 0xd8 && bytes[2] == 0xff;
    auto too_large = [&](std::uint32_t w, std::uint32_t h) {
        return make_error(ErrorCode::LimitExceeded, "image is " + std::to_string(w) + "x" +
                                                        std::to_string(h) +
                                                        " pixels, over the limit of " +
                                                        std::to_string(max_side) + " per side");
    };
    if (png) {
#if MESHPOST_HAVE_PNG
        png_image pi{};
        pi.version = PNG_IMAGE_VERSION;
        if (!png_image_begin_read_from_memory(&pi, bytes.data(), bytes.size()))
            return make_error(ErrorCode::Parse, std::string("PNG: ") + pi.message);
        if (pi.width == 0 || pi.height == 0 || pi.width > max_side || pi.height > max_side) {
            const auto w = pi.width, h = pi.height;
            png_image_free(&pi);
            return too_large(w, h);
        }
        pi.format = PNG_FORMAT_RGB;
        Image im;
        im.width = pi.width;
        im.height = pi.height;
        im.rgb.resize(PNG_IMAGE_SIZE(pi));
        const png_color white{255, 255, 255};  // under transparent pixels
        if (!png_image_finish_read(&pi, &white, im.rgb.data(), 0, nullptr))
            return make_error(ErrorCode::Parse, std::string("PNG: ") + pi.message);
        return im;
#else
        return make_error(ErrorCode::Unsupported, "PNG images: this build has no libpng");
#endif
    }
    if (jpeg) {
#if MESHPOST_HAVE_JPEG
        Image im;
        JpegError err{};
        const int rc = jpeg_decode(bytes.data(), bytes.size(), max_side, &im, &err);
        if (rc == 1) return make_error(ErrorCode::Parse, std::string("JPEG: ") + err.message);
        if (rc == 2) return too_large(im.width, im.height);
        return im;
#else
        return make_error(ErrorCode::Unsupported, "JPEG images: this build has no libjpeg");
#endif
    }
    return make_error(ErrorCode::Unsupported, "not a PNG or JPEG image");
}

Result<std::vector<std::uint8_t>> encode_jpeg(const Image& image, int quality) {
    if (image.width == 0 || image.height == 0 ||
        image.rgb.size() != std::size_t{image.width} * image.height * 3)
        return make_error(ErrorCode::Usage, "encode_jpeg: image size and pixel buffer disagree");
#if MESHPOST_HAVE_JPEG
    unsigned char* buffer = nullptr;
    unsigned long size = 0;
    JpegError err{};
    const int rc = jpeg_encode(image, std::clamp(quality, 1, 100), &buffer, &size, &err);
    std::vector<std::uint8_t> out;
    if (rc == 0 && buffer != nullptr) out.assign(buffer, buffer + size);
    std::free(buffer);  // jpeg_mem_dest's buffer is malloc'd
    if (rc != 0) return make_error(ErrorCode::Internal, std::string("JPEG: ") + err.message);
    return out;
#else
    (void)quality;
    return make_error(ErrorCode::Unsupported,
                      "JPEG output: this build has no libjpeg; write a .png instead");
#endif
}

Status write_image(const Image& image, const std::filesystem::path& file) {
    const std::string ext = lower_extension(file);
    if (ext == ".png") return write_png(image, file);
    if (ext != ".jpg" && ext != ".jpeg")
        return make_error(ErrorCode::Usage,
                          "cannot tell the picture format from the extension '" + ext +
                              "' (known: .png, .jpg, .jpeg)",
                          SourceLocation{.file = file.string()});
    auto bytes = encode_jpeg(image);
    if (!bytes) {
        Error e = std::move(bytes).error();
        e.where.file = file.string();
        return e;
    }
    const detail::PendingFile pending{file, *bytes};
    return detail::write_files_atomically(std::span(&pending, 1));
}

}  // namespace meshpost
