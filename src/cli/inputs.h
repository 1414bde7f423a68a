// The inputs of a run: files, directories, @lists, and the shard this process takes.
#pragma once

#include <string>
#include <vector>

#include "meshpost/result.h"

namespace meshpost::cli {

/// Files, directories (recursively, known extensions, sorted), @list files, "-".
Result<std::vector<std::string>> expand_inputs(const std::vector<std::string>& args);

/// The inputs at positions k with k % count == index.
std::vector<std::string> shard(const std::vector<std::string>& all, unsigned index, unsigned count);

}  // namespace meshpost::cli
