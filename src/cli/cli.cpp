#include "cli/cli.h"

#include <cstdio>

namespace meshpost::cli {
int run(int, char**) {
    std::fputs("meshpost: not built yet\n", stderr);
    return kExitInternal;
}
}  // namespace meshpost::cli
