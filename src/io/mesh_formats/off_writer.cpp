// SPDX-License-Identifier: Apache-2.0
// OFF writer, streamed through an OutputSink: "OFF", the counts, one "x y z" line
// per vertex with 9 significant digits (printf %.9g of the float, as OpenMesh's
// writer at precision 9 printed them: a float32 round trip) and one "3 a b c "
// line per triangle, the bytes OpenMesh's writer gave for a mesh it could hold.
// Unlike OpenMesh, faces on non-manifold edges or vertices are written as they are
// (OFF is a polygon soup; OpenMesh gave them copies of their vertices).
#include <charconv>
#include <string>

#include "io/bytes/output_sink.h"
#include "io/mesh_formats/readers.h"

namespace meshpost::detail {

Status write_off(const Mesh& mesh, Diagnostics& diagnostics, OutputSink& out) {
    MESHPOST_TRY(validate(mesh));
    if (!mesh.attributes.empty()) {
        std::string names;
        for (const AttributeChannel& ch : mesh.attributes)
            names += (names.empty() ? "" : ", ") + ch.name;
        diagnostics.push_back(Diagnostic{Diagnostic::Kind::Loss,
                                         "OFF output: attribute channels (" + names +
                                             ") are not written; OFF carries positions only here",
                                         {}});
    }
    out.append("OFF\n");
    out.number(mesh.positions.size());
    out.push_back(' ');
    out.number(mesh.face_count());
    out.append(" 0\n");
    char buf[64];
    auto g9 = [&](float v) {
        const auto r = std::to_chars(buf, buf + sizeof buf, static_cast<double>(v),
                                     std::chars_format::general, 9);
        out.append(buf, static_cast<std::size_t>(r.ptr - buf));
    };
    for (const Vec3f& p : mesh.positions) {
        g9(p.x);
        out.push_back(' ');
        g9(p.y);
        out.push_back(' ');
        g9(p.z);
        out.push_back('\n');
    }
    for (std::size_t c = 0; c + 2 < mesh.indices.size(); c += 3) {
        out.append("3 ", 2);
        for (int k = 0; k < 3; ++k) {
            out.number(mesh.indices[c + static_cast<std::size_t>(k)]);
            out.push_back(' ');
        }
        out.push_back('\n');
    }
    return Ok{};
}

}  // namespace meshpost::detail
