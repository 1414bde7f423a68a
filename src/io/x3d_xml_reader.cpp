#include "io/formats.h"
namespace meshpost::detail {
Result<Scene> read_x3d_xml(std::span<const std::uint8_t>, const ReadContext& ctx) {
    return make_error(ErrorCode::Unsupported, "X3D XML input is not built yet", ctx.at());
}
}  // namespace meshpost::detail
