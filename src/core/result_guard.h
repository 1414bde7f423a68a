// SPDX-License-Identifier: Apache-2.0
// Internal: the exceptions a reader or writer may meet (std::bad_alloc from any
// allocation, a std::exception from Draco, nlohmann_json, pugixml or the standard
// library) turned into an Error at the codec's entry point, so that none escapes a
// Result-returning function (ROBUSTNESS.md: bad input never crashes).
#pragma once

#include <exception>
#include <new>
#include <string>
#include <string_view>
#include <type_traits>

#include "meshpost/result.h"

namespace meshpost::detail {

/// What guard_exceptions says for each kind of exception.
struct ExceptionMessages {
    /// The whole message of the ErrorCode::LimitExceeded error for a std::bad_alloc,
    /// e.g. "out of memory while decoding Draco".
    std::string_view out_of_memory;
    /// Put before what() of any other std::exception, e.g. "Draco decoder threw: ".
    /// Empty: such exceptions are not caught here (they go on to the caller).
    std::string_view threw = {};
    /// The code of the error for such an exception.
    ErrorCode threw_code = ErrorCode::Internal;
};

/// Runs `body` (returning a Result<T> or Status) and returns what it returns; a
/// std::bad_alloc escaping it becomes ErrorCode::LimitExceeded with
/// `messages.out_of_memory`, any other std::exception `messages.threw_code` with
/// `messages.threw` + what(), both at `where`.
/// \pre `where` outlives the call (a temporary such as `ctx.at()` does).
template <class Body>
auto guard_exceptions(const ExceptionMessages& messages, const SourceLocation& where, Body&& body)
    -> std::invoke_result_t<Body&> {
    try {
        return body();
    } catch (const std::bad_alloc&) {
        return make_error(ErrorCode::LimitExceeded, std::string(messages.out_of_memory), where);
    } catch (const std::exception& e) {
        if (messages.threw.empty()) throw;
        return make_error(messages.threw_code, std::string(messages.threw) + e.what(), where);
    }
}

}  // namespace meshpost::detail
