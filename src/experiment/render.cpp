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
#include <cmath>
#include <limits>

#include "core/atomic_file.h"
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

Result<Image> render(const Mesh& mesh, const RenderOptions& o) {
    if (o.width == 0 || o.height == 0 || o.width > 16384 || o.height > 16384)
        return make_error(ErrorCode::Usage, "render: image size must be 1..16384 pixels per side");
    MESHPOST_TRY(validate(mesh));
    V3 view{o.view[0], o.view[1], o.view[2]};
    if (!(norm(view) > 0))
        return make_error(ErrorCode::Usage, "render: the view direction is zero");
    view = scale(view, 1 / norm(view));
    V3 right = cross({o.up[0], o.up[1], o.up[2]}, view);
    if (!(norm(right) > 1e-9 * norm({o.up[0], o.up[1], o.up[2]})))
        return make_error(ErrorCode::Usage, "render: the view direction is parallel to up");
    right = scale(right, 1 / norm(right));
    const V3 up = cross(view, right);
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
    if (mesh.face_count() == 0) return img;

    const RenderFrame frame = o.frame ? *o.frame : frame_of(mesh);
    const V3 centre{frame.centre[0], frame.centre[1], frame.centre[2]};
    const double radius = std::max(frame.radius, 1e-30);
    const double px_per_unit =
        0.5 * std::min(o.width, o.height) * (1 - 2 * std::clamp(o.margin, 0.0, 0.45)) / radius;

    std::vector<double> sx(mesh.vertex_count()), sy(mesh.vertex_count()), sz(mesh.vertex_count());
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
    std::vector<float> depth(std::size_t{o.width} * o.height,
                             -std::numeric_limits<float>::infinity());
    const double half_wire = 0.5 * o.wire_width;
    auto shade_of = [&](V3 n) {
        if (dot(n, view) < 0) n = scale(n, -1);  // both sides lit
        const double diffuse =
            0.2 + 0.55 * std::max(0.0, dot(n, key)) + 0.3 * std::max(0.0, dot(n, view));
        const double spec = 0.22 * std::pow(std::max(0.0, dot(n, half)), 48);
        std::array<std::uint8_t, 3> c;
        for (int k = 0; k < 3; ++k)
            c[k] = static_cast<std::uint8_t>(
                std::clamp(std::lround(o.surface[k] * diffuse + 255 * spec), 0L, 255L));
        return c;
    };

    for (std::size_t f = 0; f < mesh.face_count(); ++f) {
        const auto [i0, i1, i2] = mesh.face(f);
        const Vec3f &p0 = mesh.positions[i0], &p1 = mesh.positions[i1], &p2 = mesh.positions[i2];
        const V3 n = cross(sub({p1.x, p1.y, p1.z}, {p0.x, p0.y, p0.z}),
                           sub({p2.x, p2.y, p2.z}, {p0.x, p0.y, p0.z}));
        const double nl = norm(n);
        if (!(nl > 0)) continue;
        const std::array<std::uint8_t, 3> flat = shade_of(scale(n, 1 / nl));
        V3 cn[3] = {{0, 0, 0}, {0, 0, 0}, {0, 0, 0}};
        if (o.smooth)
            for (int k = 0; k < 3; ++k) {
                const float* v = &corner_normals[9 * f + 3 * std::size_t(k)];
                cn[k] = {v[0], v[1], v[2]};
            }

        const double x0 = sx[i0], y0 = sy[i0], x1 = sx[i1], y1 = sy[i1], x2 = sx[i2], y2 = sy[i2];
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
                } else if (o.smooth) {
                    const V3 ni = add(add(scale(cn[0], w0), scale(cn[1], w1)), scale(cn[2], w2));
                    const double l = norm(ni);
                    if (l > 0) c = shade_of(scale(ni, 1 / l));
                }
                std::copy(c.begin(), c.end(),
                          img.rgb.begin() + static_cast<std::ptrdiff_t>(3 * pi));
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

}  // namespace meshpost
