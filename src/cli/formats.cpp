#include "cli/formats.h"

namespace meshpost::cli {

Format parse_format(const std::string& s) {
    if (s.empty()) return Format::Auto;
    Format f = format_from_extension("x." + s);
    if (f == Format::Auto) f = format_from_extension(s);
    if (s == "vrml97") f = Format::Vrml;
    return f;
}

const char* extension_for(Format f) {
    switch (f) {
        case Format::Vrml:
            return "wrl";
        default:
            return to_string(f);
    }
}

}  // namespace meshpost::cli
