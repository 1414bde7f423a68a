// meshpost — pictures of meshes without a GPU or a display: a small software
// rasterizer (orthographic camera, z-buffer, flat shading with a headlight,
// optional wireframe overlay) and a PNG encoder (zlib).
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <span>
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

struct RenderOptions {
    std::uint32_t width = 800, height = 600;
    /// Direction from the model's centre towards the camera (need not be unit).
    std::array<double, 3> view{0, 0, 1};
    /// Which way is up in the picture (projected; any vector not parallel to view).
    std::array<double, 3> up{0, 1, 0};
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

/// Renders the mesh so that its bounding sphere fills the image (less the margin).
/// Both sides of a face are lit (|n . view|); zero-area faces are skipped.
/// \return Usage for a zero-sized image, a view parallel to up, or more than
///         16384 pixels per side; InvalidMesh if validate(mesh) fails.
Result<Image> render(const Mesh& mesh, const RenderOptions& options = {});

/// The images left to right, `gap` background pixels apart, top-aligned.
Image side_by_side(std::span<const Image> images, std::uint32_t gap = 8,
                   std::array<std::uint8_t, 3> background = {255, 255, 255});

/// A PNG file (colour type 2, 8 bits, filter 0 rows, zlib level 6).
Result<std::vector<std::uint8_t>> encode_png(const Image& image);

/// Writes encode_png(image) atomically to `file`.
Status write_png(const Image& image, const std::filesystem::path& file);

}  // namespace meshpost
