// Placeholder until the Draco/glTF readers and writers land (issue #3): these
// formats are reported as unsupported, never faked.
#include "io/formats.h"

namespace meshpost::detail {

Result<std::vector<EncodedFile>> write_gltf(const Scene&, Format, const WriteOptions&,
                                            const std::string&, Diagnostics&) {
    return make_error(ErrorCode::Unsupported, "glTF output is not built yet");
}

}  // namespace meshpost::detail
