// SPDX-License-Identifier: Apache-2.0
// A 5x7 pixel font for picture labels (render.h: draw_text, text_size,
// with_caption). The glyphs are the classic 5x7 dot-matrix shapes, one byte per
// row, bit 4 the leftmost column (lower case as on the HD44780's 5x7 ROM, its
// descenders raised into the 7 rows). Other characters are drawn as '?'.
#include <algorithm>
#include <cstddef>

#include "meshpost/experiment/render.h"

namespace meshpost {
namespace {

constexpr int kGlyphW = 5, kGlyphH = 7, kAdvance = 6, kLineHeight = 9;

struct Glyph {
    char c;
    std::uint8_t rows[7];
};

// clang-format off
constexpr Glyph kGlyphs[] = {
    {' ', {0, 0, 0, 0, 0, 0, 0}},
    {'A', {0b01110, 0b10001, 0b10001, 0b11111, 0b10001, 0b10001, 0b10001}},
    {'B', {0b11110, 0b10001, 0b10001, 0b11110, 0b10001, 0b10001, 0b11110}},
    {'C', {0b01110, 0b10001, 0b10000, 0b10000, 0b10000, 0b10001, 0b01110}},
    {'D', {0b11100, 0b10010, 0b10001, 0b10001, 0b10001, 0b10010, 0b11100}},
    {'E', {0b11111, 0b10000, 0b10000, 0b11110, 0b10000, 0b10000, 0b11111}},
    {'F', {0b11111, 0b10000, 0b10000, 0b11110, 0b10000, 0b10000, 0b10000}},
    {'G', {0b01110, 0b10001, 0b10000, 0b10111, 0b10001, 0b10001, 0b01111}},
    {'H', {0b10001, 0b10001, 0b10001, 0b11111, 0b10001, 0b10001, 0b10001}},
    {'I', {0b01110, 0b00100, 0b00100, 0b00100, 0b00100, 0b00100, 0b01110}},
    {'J', {0b00111, 0b00010, 0b00010, 0b00010, 0b00010, 0b10010, 0b01100}},
    {'K', {0b10001, 0b10010, 0b10100, 0b11000, 0b10100, 0b10010, 0b10001}},
    {'L', {0b10000, 0b10000, 0b10000, 0b10000, 0b10000, 0b10000, 0b11111}},
    {'M', {0b10001, 0b11011, 0b10101, 0b10101, 0b10001, 0b10001, 0b10001}},
    {'N', {0b10001, 0b10001, 0b11001, 0b10101, 0b10011, 0b10001, 0b10001}},
    {'O', {0b01110, 0b10001, 0b10001, 0b10001, 0b10001, 0b10001, 0b01110}},
    {'P', {0b11110, 0b10001, 0b10001, 0b11110, 0b10000, 0b10000, 0b10000}},
    {'Q', {0b01110, 0b10001, 0b10001, 0b10001, 0b10101, 0b10010, 0b01101}},
    {'R', {0b11110, 0b10001, 0b10001, 0b11110, 0b10100, 0b10010, 0b10001}},
    {'S', {0b01111, 0b10000, 0b10000, 0b01110, 0b00001, 0b00001, 0b11110}},
    {'T', {0b11111, 0b00100, 0b00100, 0b00100, 0b00100, 0b00100, 0b00100}},
    {'U', {0b10001, 0b10001, 0b10001, 0b10001, 0b10001, 0b10001, 0b01110}},
    {'V', {0b10001, 0b10001, 0b10001, 0b10001, 0b10001, 0b01010, 0b00100}},
    {'W', {0b10001, 0b10001, 0b10001, 0b10101, 0b10101, 0b10101, 0b01010}},
    {'X', {0b10001, 0b10001, 0b01010, 0b00100, 0b01010, 0b10001, 0b10001}},
    {'Y', {0b10001, 0b10001, 0b10001, 0b01010, 0b00100, 0b00100, 0b00100}},
    {'Z', {0b11111, 0b00001, 0b00010, 0b00100, 0b01000, 0b10000, 0b11111}},
    {'a', {0, 0, 0b01110, 0b00001, 0b01111, 0b10001, 0b01111}},
    {'b', {0b10000, 0b10000, 0b10110, 0b11001, 0b10001, 0b10001, 0b11110}},
    {'c', {0, 0, 0b01110, 0b10000, 0b10000, 0b10001, 0b01110}},
    {'d', {0b00001, 0b00001, 0b01101, 0b10011, 0b10001, 0b10001, 0b01111}},
    {'e', {0, 0, 0b01110, 0b10001, 0b11111, 0b10000, 0b01110}},
    {'f', {0b00110, 0b01001, 0b01000, 0b11100, 0b01000, 0b01000, 0b01000}},
    {'g', {0, 0b01111, 0b10001, 0b10001, 0b01111, 0b00001, 0b01110}},
    {'h', {0b10000, 0b10000, 0b10110, 0b11001, 0b10001, 0b10001, 0b10001}},
    {'i', {0b00100, 0, 0b01100, 0b00100, 0b00100, 0b00100, 0b01110}},
    {'j', {0b00010, 0, 0b00110, 0b00010, 0b00010, 0b10010, 0b01100}},
    {'k', {0b10000, 0b10000, 0b10010, 0b10100, 0b11000, 0b10100, 0b10010}},
    {'l', {0b01100, 0b00100, 0b00100, 0b00100, 0b00100, 0b00100, 0b01110}},
    {'m', {0, 0, 0b11010, 0b10101, 0b10101, 0b10001, 0b10001}},
    {'n', {0, 0, 0b10110, 0b11001, 0b10001, 0b10001, 0b10001}},
    {'o', {0, 0, 0b01110, 0b10001, 0b10001, 0b10001, 0b01110}},
    {'p', {0, 0, 0b11110, 0b10001, 0b11110, 0b10000, 0b10000}},
    {'q', {0, 0, 0b01101, 0b10011, 0b01111, 0b00001, 0b00001}},
    {'r', {0, 0, 0b10110, 0b11001, 0b10000, 0b10000, 0b10000}},
    {'s', {0, 0, 0b01110, 0b10000, 0b01110, 0b00001, 0b11110}},
    {'t', {0b01000, 0b01000, 0b11100, 0b01000, 0b01000, 0b01001, 0b00110}},
    {'u', {0, 0, 0b10001, 0b10001, 0b10001, 0b10011, 0b01101}},
    {'v', {0, 0, 0b10001, 0b10001, 0b10001, 0b01010, 0b00100}},
    {'w', {0, 0, 0b10001, 0b10001, 0b10101, 0b10101, 0b01010}},
    {'x', {0, 0, 0b10001, 0b01010, 0b00100, 0b01010, 0b10001}},
    {'y', {0, 0, 0b10001, 0b10001, 0b01111, 0b00001, 0b01110}},
    {'z', {0, 0, 0b11111, 0b00010, 0b00100, 0b01000, 0b11111}},
    {'0', {0b01110, 0b10001, 0b10011, 0b10101, 0b11001, 0b10001, 0b01110}},
    {'1', {0b00100, 0b01100, 0b00100, 0b00100, 0b00100, 0b00100, 0b01110}},
    {'2', {0b01110, 0b10001, 0b00001, 0b00010, 0b00100, 0b01000, 0b11111}},
    {'3', {0b11111, 0b00010, 0b00100, 0b00010, 0b00001, 0b10001, 0b01110}},
    {'4', {0b00010, 0b00110, 0b01010, 0b10010, 0b11111, 0b00010, 0b00010}},
    {'5', {0b11111, 0b10000, 0b11110, 0b00001, 0b00001, 0b10001, 0b01110}},
    {'6', {0b00110, 0b01000, 0b10000, 0b11110, 0b10001, 0b10001, 0b01110}},
    {'7', {0b11111, 0b00001, 0b00010, 0b00100, 0b01000, 0b01000, 0b01000}},
    {'8', {0b01110, 0b10001, 0b10001, 0b01110, 0b10001, 0b10001, 0b01110}},
    {'9', {0b01110, 0b10001, 0b10001, 0b01111, 0b00001, 0b00010, 0b01100}},
    {'.', {0, 0, 0, 0, 0, 0b01100, 0b01100}},
    {',', {0, 0, 0, 0, 0b01100, 0b00100, 0b01000}},
    {':', {0, 0b01100, 0b01100, 0, 0b01100, 0b01100, 0}},
    {';', {0, 0b01100, 0b01100, 0, 0b01100, 0b00100, 0b01000}},
    {'-', {0, 0, 0, 0b11111, 0, 0, 0}},
    {'+', {0, 0b00100, 0b00100, 0b11111, 0b00100, 0b00100, 0}},
    {'=', {0, 0, 0b11111, 0, 0b11111, 0, 0}},
    {'%', {0b11000, 0b11001, 0b00010, 0b00100, 0b01000, 0b10011, 0b00011}},
    {'(', {0b00010, 0b00100, 0b01000, 0b01000, 0b01000, 0b00100, 0b00010}},
    {')', {0b01000, 0b00100, 0b00010, 0b00010, 0b00010, 0b00100, 0b01000}},
    {'[', {0b01110, 0b01000, 0b01000, 0b01000, 0b01000, 0b01000, 0b01110}},
    {']', {0b01110, 0b00010, 0b00010, 0b00010, 0b00010, 0b00010, 0b01110}},
    {'<', {0b00010, 0b00100, 0b01000, 0b10000, 0b01000, 0b00100, 0b00010}},
    {'>', {0b01000, 0b00100, 0b00010, 0b00001, 0b00010, 0b00100, 0b01000}},
    {'/', {0, 0b00001, 0b00010, 0b00100, 0b01000, 0b10000, 0}},
    {'_', {0, 0, 0, 0, 0, 0, 0b11111}},
    {'*', {0, 0b00100, 0b10101, 0b01110, 0b10101, 0b00100, 0}},
    {'\'', {0b01100, 0b00100, 0b01000, 0, 0, 0, 0}},
    {'"', {0b01010, 0b01010, 0b01010, 0, 0, 0, 0}},
    {'!', {0b00100, 0b00100, 0b00100, 0b00100, 0b00100, 0, 0b00100}},
    {'?', {0b01110, 0b10001, 0b00001, 0b00010, 0b00100, 0, 0b00100}},
    {'#', {0b01010, 0b01010, 0b11111, 0b01010, 0b11111, 0b01010, 0b01010}},
};
// clang-format on

const Glyph& glyph(char c) {
    for (const Glyph& g : kGlyphs)
        if (g.c == c) return g;
    for (const Glyph& g : kGlyphs)
        if (g.c == '?') return g;
    return kGlyphs[0];
}

}  // namespace

std::array<std::uint32_t, 2> text_size(std::string_view text, std::uint32_t scale) noexcept {
    std::uint32_t lines = 1, longest = 0, current = 0;
    for (const char c : text) {
        if (c == '\n') {
            ++lines;
            current = 0;
            continue;
        }
        longest = std::max(longest, ++current);
    }
    const std::uint32_t w = longest ? (longest * kAdvance - (kAdvance - kGlyphW)) * scale : 0;
    return {w, (lines * kLineHeight - (kLineHeight - kGlyphH)) * scale};
}

void draw_text(Image& image, std::uint32_t x, std::uint32_t y, std::string_view text,
               std::uint32_t scale, std::array<std::uint8_t, 3> colour) {
    std::uint32_t cx = x, cy = y;
    for (const char c : text) {
        if (c == '\n') {
            cx = x;
            cy += kLineHeight * scale;
            continue;
        }
        const Glyph& g = glyph(c);
        for (int r = 0; r < kGlyphH; ++r)
            for (int k = 0; k < kGlyphW; ++k) {
                if (!(g.rows[r] >> (kGlyphW - 1 - k) & 1)) continue;
                for (std::uint32_t dy = 0; dy < scale; ++dy)
                    for (std::uint32_t dx = 0; dx < scale; ++dx) {
                        const std::uint64_t px = cx + std::uint64_t(k) * scale + dx;
                        const std::uint64_t py = cy + std::uint64_t(r) * scale + dy;
                        if (px >= image.width || py >= image.height) continue;
                        std::copy(colour.begin(), colour.end(),
                                  image.rgb.begin() +
                                      static_cast<std::ptrdiff_t>((py * image.width + px) * 3));
                    }
            }
        cx += kAdvance * scale;
    }
}

Image with_caption(const Image& image, std::string_view text, std::uint32_t scale) {
    const std::uint32_t pad = 4 * scale;
    const auto [tw, th] = text_size(text, scale);
    Image out;
    out.width = std::max(image.width, tw + 2 * pad);
    out.height = image.height + th + 2 * pad;
    out.rgb.assign(std::size_t{out.width} * out.height * 3, 255);
    // Each line centred on its own.
    std::uint32_t line_y = pad;
    std::size_t start = 0;
    while (start <= text.size()) {
        const std::size_t end = std::min(text.find('\n', start), text.size());
        const std::string_view line = text.substr(start, end - start);
        const std::uint32_t lw = text_size(line, scale)[0];
        draw_text(out, (out.width - lw) / 2, line_y, line, scale);
        line_y += kLineHeight * scale;
        start = end + 1;
    }
    const std::uint32_t x0 = (out.width - image.width) / 2, y0 = th + 2 * pad;
    for (std::uint32_t y = 0; y < image.height; ++y)
        std::copy_n(
            image.rgb.begin() + static_cast<std::ptrdiff_t>(std::size_t{y} * image.width * 3),
            std::size_t{image.width} * 3,
            out.rgb.begin() +
                static_cast<std::ptrdiff_t>((std::size_t{y0 + y} * out.width + x0) * 3));
    return out;
}

}  // namespace meshpost
