// `meshpost render IN -o out.png`: a flat-shaded picture, optionally with wireframe.
#include <iostream>

#include "cli/cli.h"
#include "cli/pipeline.h"
#include "cli/quality_cmds.h"

namespace meshpost::cli {

int run_render(const RenderArgs& args) {
    auto mesh = read_flat_mesh(args.input, args.read);
    if (!mesh) {
        std::cerr << "meshpost: " << mesh.error().to_string() << "\n";
        return exit_code_for(mesh.error(), false);
    }
    auto image = render(*mesh, args.render);
    if (!image) {
        Error e = std::move(image).error();
        e.where.file = args.input;
        std::cerr << "meshpost: " << e.to_string() << "\n";
        return exit_code_for(e, false);
    }
    const Status s = write_png(*image, args.output);
    if (!s) {
        std::cerr << "meshpost: " << s.error().to_string() << "\n";
        return exit_code_for(s.error(), true);
    }
    return kExitOk;
}

}  // namespace meshpost::cli
