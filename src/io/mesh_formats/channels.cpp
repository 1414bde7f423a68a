// SPDX-License-Identifier: Apache-2.0
// Attribute channels as mesh_from_draco (io/draco/draco_convert.cpp) built them from
// a decoded Draco mesh, for the readers that replaced Draco's decoders: values
// deduplicated by bits, per vertex where every point of a vertex agrees.
#include <bit>
#include <cstring>

#include "io/mesh_formats/readers.h"

namespace meshpost::detail {

std::uint32_t number_equal_floats(const float* values, std::size_t count, int comps,
                                  std::vector<std::uint32_t>& canon) {
    canon.resize(count);
    const auto row = static_cast<std::size_t>(comps);
    auto same = [&](std::size_t a, std::size_t b) {
        for (std::size_t c = 0; c < row; ++c)
            if (std::bit_cast<std::uint32_t>(values[a * row + c]) !=
                std::bit_cast<std::uint32_t>(values[b * row + c]))
                return false;
        return true;
    };
    std::size_t capacity = 16;
    while (capacity < 2 * count) capacity *= 2;
    // A slot holds the upper 32 bits of the hash beside the index of a first copy,
    // so that most probes are decided without touching the values.
    constexpr std::uint64_t kEmpty = ~std::uint64_t{0};
    std::vector<std::uint64_t> slots(capacity, kEmpty);
    std::uint32_t distinct = 0;
    for (std::size_t i = 0; i < count; ++i) {
        std::uint64_t h = 0x9e3779b97f4a7c15ull;
        for (std::size_t c = 0; c < row; ++c)
            h = (h ^ std::bit_cast<std::uint32_t>(values[i * row + c])) * 0xff51afd7ed558ccdull;
        h ^= h >> 32;
        const std::uint64_t tag = h & 0xffffffff00000000ull;
        std::size_t slot = static_cast<std::size_t>(h) & (capacity - 1);
        for (;; slot = (slot + 1) & (capacity - 1)) {
            const std::uint64_t e = slots[slot];
            if (e == kEmpty) {
                slots[slot] = tag | i;
                canon[i] = distinct++;
                break;
            }
            const auto f = static_cast<std::uint32_t>(e);
            if ((e & 0xffffffff00000000ull) == tag && same(f, i)) {
                canon[i] = canon[f];
                break;
            }
        }
    }
    return distinct;
}

AttributeChannel channel_like_draco(std::string name, AttributeKind kind, int comps,
                                    std::vector<float> values,
                                    std::span<const std::uint32_t> point_vertex,
                                    std::span<const std::uint32_t> point_value,
                                    std::span<const std::uint32_t> corner_value,
                                    std::size_t vertex_count) {
    AttributeChannel ch;
    ch.name = std::move(name);
    ch.kind = kind;
    ch.components = static_cast<std::uint8_t>(comps);
    const auto row = static_cast<std::size_t>(comps);
    const std::size_t raw = values.size() / row;
    std::vector<std::uint32_t> canon;
    const std::uint32_t distinct = number_equal_floats(values.data(), raw, comps, canon);
    if (distinct < raw) {
        std::uint32_t filled = 0;
        for (std::size_t i = 0; i < raw && filled < distinct; ++i)
            if (canon[i] == filled) {  // first copies come in order
                std::memmove(values.data() + filled * row, values.data() + i * row,
                             row * sizeof(float));
                ++filled;
            }
        values.resize(std::size_t{distinct} * row);
    }
    std::vector<std::uint32_t> value_of_vertex(vertex_count, kInvalidIndex);
    bool per_vertex = true;
    for (std::size_t p = 0; p < point_vertex.size() && per_vertex; ++p) {
        std::uint32_t& slot = value_of_vertex[point_vertex[p]];
        const std::uint32_t v = canon[point_value[p]];
        if (slot == kInvalidIndex)
            slot = v;
        else if (slot != v)
            per_vertex = false;
    }
    if (per_vertex) {
        bool identity = distinct == vertex_count;
        for (std::size_t v = 0; v < vertex_count && identity; ++v)
            identity = value_of_vertex[v] == v;
        ch.binding = Binding::PerVertex;
        if (identity) {
            ch.values = std::move(values);
        } else {
            ch.values.assign(vertex_count * row, 0.0f);
            for (std::size_t v = 0; v < vertex_count; ++v)
                if (value_of_vertex[v] != kInvalidIndex)
                    std::memcpy(ch.values.data() + v * row,
                                values.data() + std::size_t{value_of_vertex[v]} * row,
                                row * sizeof(float));
        }
        return ch;
    }
    ch.binding = Binding::PerCorner;
    ch.values = std::move(values);
    ch.indices.resize(corner_value.size());
    for (std::size_t c = 0; c < corner_value.size(); ++c) ch.indices[c] = canon[corner_value[c]];
    return ch;
}

}  // namespace meshpost::detail
