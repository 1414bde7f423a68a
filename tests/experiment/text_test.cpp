// SPDX-License-Identifier: Apache-2.0
// The picture labels' 5x7 font (experiment/text.cpp): lower case has glyphs of its
// own (before, labels came out upper case), every printable ASCII letter and digit
// is a glyph, not the '?' drawn for a character the font lacks.
#include <gtest/gtest.h>

#include <set>
#include <string>
#include <vector>

#include "meshpost/experiment/render.h"

namespace meshpost {
namespace {

// The pixels a character sets, as a 5x7 bit pattern.
std::vector<bool> pattern(char c) {
    Image im;
    im.width = 5;
    im.height = 7;
    im.rgb.assign(5 * 7 * 3, 255);
    draw_text(im, 0, 0, std::string(1, c), 1, {0, 0, 0});
    std::vector<bool> on;
    for (std::uint32_t y = 0; y < 7; ++y)
        for (std::uint32_t x = 0; x < 5; ++x) on.push_back(im.pixel(x, y)[0] == 0);
    return on;
}

TEST(Text, LowerCaseLettersHaveTheirOwnGlyphs) {
    const std::vector<bool> unknown = pattern('~');  // not in the font: drawn as '?'
    EXPECT_EQ(unknown, pattern('?'));
    std::set<std::vector<bool>> seen;
    for (char c = 'a'; c <= 'z'; ++c) {
        const std::vector<bool> lower = pattern(c);
        EXPECT_NE(lower, unknown) << c;
        EXPECT_NE(lower, pattern(static_cast<char>(c - 'a' + 'A'))) << c;
        EXPECT_TRUE(seen.insert(lower).second) << c << " looks like another letter";
    }
    for (char c = 'A'; c <= 'Z'; ++c) EXPECT_NE(pattern(c), unknown) << c;
    // x-height letters leave the top rows (the ascenders' rows) empty.
    for (const char c : std::string("acemnorsuvwxz")) {
        const std::vector<bool> p = pattern(c);
        for (int k = 0; k < 5; ++k) EXPECT_FALSE(p[static_cast<std::size_t>(k)]) << c;
    }
}

}  // namespace
}  // namespace meshpost
