// SPDX-License-Identifier: Apache-2.0
// Relative URLs of a VRML / X3D scene (Inline, Anchor, ImageTexture, MovieTexture,
// AudioClip, Background *Url, Script, EXTERNPROTO / ExternProtoDeclare) rewritten so that
// they resolve from the directory of the output rather than of the input.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "meshpost/scene.h"

namespace meshpost::detail {

/// Rewrites every relative URL of `scene` (kept node text, extra fields, texture URIs)
/// from `input`'s directory to `output`'s ("-" stands for the current directory). URLs
/// with a scheme (http:, urn:, data:, javascript:, ...), absolute paths and fragments
/// alone (#Viewpoint) are left as they are. Returns how many URLs changed. A URL that
/// names no file beside the input, or sits in text that does not parse, is kept as
/// written and named in a warning.
std::size_t rebase_urls(Scene& scene, const std::filesystem::path& input,
                        const std::filesystem::path& output, Diagnostics& diagnostics);

/// One URL rewritten from `from_dir` to `to_dir` (both absolute); unchanged when it has a
/// scheme, is absolute, is a bare fragment, or names no file in `from_dir` (then it is
/// added to `missing`, once).
std::string rebase_url(const std::string& url, const std::filesystem::path& from_dir,
                       const std::filesystem::path& to_dir,
                       std::vector<std::string>* missing = nullptr);

}  // namespace meshpost::detail
