// Placeholder until the VRML97/X3D reader and writer land (issue #4): these
// formats are reported as unsupported, never faked.
#include "io/formats.h"

namespace meshpost::detail {

Result<Scene> read_vrml(std::span<const std::uint8_t>, Format, const ReadContext& ctx) {
    return make_error(ErrorCode::Unsupported, "VRML/X3D classic input is not built yet", ctx.at());
}
Result<Scene> read_x3d_xml(std::span<const std::uint8_t>, const ReadContext& ctx) {
    return make_error(ErrorCode::Unsupported, "X3D XML input is not built yet", ctx.at());
}
Result<std::vector<EncodedFile>> write_vrml(const Scene&, Format, const WriteOptions&,
                                            const std::string&, Diagnostics&) {
    return make_error(ErrorCode::Unsupported, "VRML/X3D output is not built yet");
}

}  // namespace meshpost::detail
