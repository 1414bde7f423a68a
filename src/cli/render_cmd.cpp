// SPDX-License-Identifier: Apache-2.0
// `meshpost render IN... -o out.png`: one shaded panel per input, side by side,
// all framed by the first input's bounding sphere (the same camera), each with an
// optional label, optionally with wireframe.
#include <iostream>

#include "cli/cli.h"
#include "cli/pipeline.h"
#include "cli/quality_cmds.h"

namespace meshpost::cli {
namespace {

/// "\\n" (backslash, n) as typed on a command line becomes a line break.
std::string unescape_lines(std::string s) {
    for (std::size_t at = s.find("\\n"); at != std::string::npos; at = s.find("\\n", at))
        s.replace(at, 2, "\n");
    return s;
}

}  // namespace

int run_render(const RenderArgs& args) {
    if (!args.labels.empty() && args.labels.size() != args.inputs.size()) {
        std::cerr << "meshpost: error: " << args.labels.size() << " --label for "
                  << args.inputs.size() << " inputs (give one per input, or none)\n";
        return kExitUsage;
    }
    RenderOptions ro = args.render;
    std::vector<Image> panels;
    for (std::size_t i = 0; i < args.inputs.size(); ++i) {
        auto mesh = read_flat_mesh(args.inputs[i], args.read);
        if (!mesh) {
            std::cerr << "meshpost: " << mesh.error().to_string() << "\n";
            return exit_code_for(mesh.error(), false);
        }
        if (i == 0 && !ro.frame) ro.frame = frame_of(*mesh);
        auto image = render(*mesh, ro);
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
    const Status s = write_png(out, args.output);
    if (!s) {
        std::cerr << "meshpost: " << s.error().to_string() << "\n";
        return exit_code_for(s.error(), true);
    }
    return kExitOk;
}

}  // namespace meshpost::cli
