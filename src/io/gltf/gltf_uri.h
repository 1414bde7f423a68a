// SPDX-License-Identifier: Apache-2.0
// Internal: how a glTF file's URIs become file names, shared by the glTF reader
// (gltf_reader.cpp: which buffers and images it reads), its writer (gltf_writer.cpp:
// what it names the images beside a .gltf) and the command line (cli/read_files.cpp:
// which files a run reads and an output would replace), so that all three agree.
#pragma once

#include <string>

namespace meshpost::detail {

/// `s` with every "%XX" (two hex digits) replaced by that byte; anything else as is.
std::string percent_decode(const std::string& s);

/// ROBUSTNESS G8: a plain relative path below the glTF file's directory -- not
/// empty, no leading '/', no '\\', no ':' (a scheme or drive letter), no "..".
bool is_safe_relative(const std::string& path);

/// The name the glTF writer first tries for an image beside an output whose stem is
/// `base`: "<base>_<the file name of uri>", or that file name itself when it starts
/// with "<base>_" already (a .gltf written over itself keeps its names); "" when the
/// file name is not plain (letters, digits, '.', '_', '-', not starting with '.'),
/// where the writer numbers the image instead.
std::string prefixed_image_name(const std::string& uri, const std::string& base);

}  // namespace meshpost::detail
