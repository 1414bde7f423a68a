// SPDX-License-Identifier: Apache-2.0
// Format names as the command line spells them (--to, --format, --input-format),
// over the library's one table (meshpost/format.h format_names()), with a
// did-you-mean for typos.
#pragma once

#include <span>
#include <string>
#include <vector>

#include "meshpost/io.h"
#include "meshpost/result.h"

namespace meshpost::cli {

/// A format name (case-insensitive; "" -> Format::Auto). Unknown names are a
/// usage error naming the option, the known names and the closest one.
Result<Format> parse_format_option(const std::string& name, const char* option);
/// As parse_format_option, for names already checked; unknown -> Format::Auto.
Format parse_format(const std::string& s);
/// Whether a format name or file name asks for gzip (.gz, .wrz, .x3dz, .x3dvz).
bool is_gzip_name(const std::string& name);
/// The file extension written in batch mode for a --to name ("wrz" stays "wrz").
std::string extension_for(const std::string& to_name, Format f);

/// Optimal string alignment distance: insertions, deletions, substitutions and
/// swaps of neighbours ("gbl" is one step from "glb").
std::size_t edit_distance(const std::string& a, const std::string& b);

/// The candidate closest to `s` by edit distance, if close enough to be a typo.
std::string did_you_mean(const std::string& s, const std::vector<std::string>& candidates);

/// "glb, gltf, drc, ..." (the canonical names).
std::string known_format_list();

}  // namespace meshpost::cli
