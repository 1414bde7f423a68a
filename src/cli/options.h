// The CLI's one number-list parser (issue 23: two copies, both on the
// locale-dependent std::stod).
#pragma once

#include <string_view>
#include <vector>

namespace meshpost::cli {

/// "0.5,1,2" (items split at `sep`, blanks around an item allowed, a leading '+'
/// accepted) as numbers, read with std::from_chars: locale-free, exact round trip.
/// \throw CLI::ValidationError naming `option` and the item that is not a number.
std::vector<double> parse_number_list(std::string_view text, char sep, const char* option);

}  // namespace meshpost::cli
