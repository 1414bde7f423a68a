// SPDX-License-Identifier: Apache-2.0
// meshpost — pictures of meshes without a GPU or a display: a small software
// rasterizer (orthographic camera, z-buffer, smooth or flat shading with a key
// light, optional wireframe overlay), a small bitmap font for labels, and a PNG
// encoder (zlib).
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "meshpost/mesh.h"
#include "meshpost/result.h"

namespace meshpost {

/// An 8-bit RGB image, rows top to bottom.
struct Image {
    std::uint32_t width = 0, height = 0;
    std::vector<std::uint8_t> rgb;  ///< width * height * 3 bytes

    std::array<std::uint8_t, 3> pixel(std::uint32_t x, std::uint32_t y) const noexcept {
        const std::size_t i = (std::size_t{y} * width + x) * 3;
        return {rgb[i], rgb[i + 1], rgb[i + 2]};
    }
};

/// What the camera looks at: a sphere that fills the image (less the margin).
struct RenderFrame {
    std::array<double, 3> centre{0, 0, 0};
    double radius = 1;
};

/// The bounding sphere of the mesh's bounding box (the default frame).
RenderFrame frame_of(const Mesh& mesh) noexcept;

struct RenderOptions {
    std::uint32_t width = 800, height = 600;
    /// The same frame for several meshes gives them the same camera; empty = the
    /// mesh's own frame_of().
    std::optional<RenderFrame> frame;
    /// Direction from the model's centre towards the camera (need not be unit).
    std::array<double, 3> view{0, 0, 1};
    /// Which way is up in the picture (projected; any vector not parallel to view).
    std::array<double, 3> up{0, 1, 0};
    /// Smooth shading: per-corner normals (area-weighted over the faces around the
    /// vertex within crease_angle_deg of the face, VRML creaseAngle semantics, from
    /// the geometry, not from the file's normals) interpolated across each triangle.
    /// false: one normal per face (flat shading).
    bool smooth = true;
    double crease_angle_deg = 40;
    /// Key light direction in camera space (x right, y up, z towards the camera):
    /// above left of the view, so that the faces of a box get different shades.
    /// A weaker fill light comes from the camera; a white highlight from the key.
    std::array<double, 3> light{-0.59, 0.58, 0.56};
    /// Draw every triangle edge over the shading (as the paper's Figures 8 and 9).
    bool wireframe = false;
    /// Wire width in pixels.
    double wire_width = 1.0;
    /// Fraction of the smaller image side left empty around the model.
    double margin = 0.05;
    std::array<std::uint8_t, 3> background{255, 255, 255};
    std::array<std::uint8_t, 3> surface{186, 196, 222};
    std::array<std::uint8_t, 3> wire{30, 30, 40};
};

/// Renders the mesh so that the frame (default: its bounding sphere) fills the
/// image (less the margin). Both sides of a face are lit (normals turned towards
/// the camera); zero-area faces are skipped.
/// \return Usage for a zero-sized image, a view parallel to up, or more than
///         16384 pixels per side; InvalidMesh if validate(mesh) fails.
Result<Image> render(const Mesh& mesh, const RenderOptions& options = {});

/// One mesh of a picture: its colour and, optionally, its base colour texture
/// sampled with one of its channels (u right, v up as meshpost stores texture
/// coordinates; repeated or clamped per axis). The texel replaces the colour.
struct RenderPart {
    const Mesh* mesh = nullptr;
    std::array<std::uint8_t, 3> surface{186, 196, 222};
    const Image* texture = nullptr;
    const AttributeChannel* texcoords = nullptr;  ///< a channel of *mesh, 2+ components
    bool repeat_s = true, repeat_t = true;
    /// Applied to the texture coordinates before sampling: (u', v', 1) = M (u, v, 1),
    /// M a 3x3 column-major matrix in meshpost's convention (v up from the image's
    /// bottom row; render_cmd converts a glTF KHR_texture_transform to it).
    std::optional<std::array<float, 9>> uv_transform;
};

/// The parts drawn into one image with one depth buffer (render(mesh) is one part
/// with options.surface). Without options.frame the frame is frame_of() of all
/// parts' positions.
/// \return as render(mesh); InvalidMesh also for a texcoords channel that is not
///         the mesh's or has fewer than 2 components.
Result<Image> render(std::span<const RenderPart> parts, const RenderOptions& options = {});

/// The frame that makes the parts fill the picture as seen from options.view and
/// options.up: centred on their projected bounding rectangle, sized so that the
/// rectangle fits width x height less the margin (frame_of() is the bounding
/// sphere, which leaves most of the picture empty).
RenderFrame fit_frame(std::span<const RenderPart> parts, const RenderOptions& options);

/// Decodes a PNG or JPEG image (by its signature) to RGB, at most max_side pixels
/// per side (checked before the pixels are allocated).
/// \return Unsupported for another format or one this build cannot decode
///         (image_formats_supported()), Parse for a corrupt image, LimitExceeded
///         for a larger one.
Result<Image> decode_image(std::span<const std::uint8_t> bytes, std::uint32_t max_side = 8192);

/// What this build reads and writes besides PNG output: "png" (decoding), "jpeg".
bool image_format_supported(std::string_view name) noexcept;

/// The images left to right, `gap` background pixels apart, top-aligned.
Image side_by_side(std::span<const Image> images, std::uint32_t gap = 8,
                   std::array<std::uint8_t, 3> background = {255, 255, 255});

/// Draws `text` with a built-in 5x7 pixel font (ASCII; lower case is drawn as
/// upper case, other characters as '?'), each font pixel `scale` x `scale` image
/// pixels, its top left corner at (x, y); '\n' starts a new line. Clipped to the
/// image.
void draw_text(Image& image, std::uint32_t x, std::uint32_t y, std::string_view text,
               std::uint32_t scale = 2, std::array<std::uint8_t, 3> colour = {0, 0, 0});

/// Width and height in pixels of draw_text(text, scale).
std::array<std::uint32_t, 2> text_size(std::string_view text, std::uint32_t scale = 2) noexcept;

/// The image with a white strip above it holding `text` (draw_text, centred lines).
Image with_caption(const Image& image, std::string_view text, std::uint32_t scale = 2);

/// A PNG file (colour type 2, 8 bits, filter 0 rows, zlib level 6).
Result<std::vector<std::uint8_t>> encode_png(const Image& image);

/// Writes encode_png(image) atomically to `file`.
Status write_png(const Image& image, const std::filesystem::path& file);

/// A baseline JPEG file (libjpeg), quality 1..100.
/// \return Unsupported if this build has no JPEG library.
Result<std::vector<std::uint8_t>> encode_jpeg(const Image& image, int quality = 92);

/// Writes the image atomically as its extension says: .png, or .jpg/.jpeg.
/// \return Usage for another extension (naming the ones known); Unsupported for
///         JPEG in a build without a JPEG library.
Status write_image(const Image& image, const std::filesystem::path& file);

}  // namespace meshpost
