// Placeholder until the Draco/glTF readers and writers land (issue #3): these
// formats are reported as unsupported, never faked.
#include "io/formats.h"

namespace meshpost::detail {

Result<Scene> read_gltf(std::span<const std::uint8_t>, const ReadContext& ctx) {
    return make_error(ErrorCode::Unsupported, "glTF input is not built yet", ctx.at());
}
Result<std::vector<EncodedFile>> write_gltf(const Scene&, Format, const WriteOptions&,
                                            const std::string&, Diagnostics&) {
    return make_error(ErrorCode::Unsupported, "glTF output is not built yet");
}

}  // namespace meshpost::detail
