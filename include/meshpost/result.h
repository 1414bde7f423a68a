// SPDX-License-Identifier: Apache-2.0
// meshpost — errors, diagnostics and Result<T>.
//
// No exception crosses the public API for anything an input can cause: failures
// come back as Result<T> (member names follow std::expected so it can be swapped
// at C++23), repairs and losses as Diagnostic.
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <variant>
#include <vector>

namespace meshpost {

/// What kind of failure an Error is. Each maps to one CLI exit code.
enum class ErrorCode : std::uint8_t {
    Io,             ///< a file could not be opened, read or written
    Parse,          ///< the input is malformed (syntax, truncation, bad index)
    Unsupported,    ///< valid input that meshpost cannot handle
    InvalidMesh,    ///< the mesh violates a precondition of the operation
    LimitExceeded,  ///< a resource limit (Limits, RefineOptions) was hit
    Usage,          ///< the caller passed bad options
    Internal,       ///< a bug: an invariant did not hold
};

/// Stable upper-case name of a code, e.g. "PARSE".
const char* to_string(ErrorCode code) noexcept;

/// Where in an input something happened. Text formats fill line/column (1-based),
/// binary formats byte_offset; 0 means "not known".
struct SourceLocation {
    std::string file;
    std::uint32_t line = 0;
    std::uint32_t column = 0;
    std::uint64_t byte_offset = 0;
    bool has_byte_offset = false;

    /// "file:line:col", "file@byte N" or "file".
    std::string to_string() const;
};

/// A failure. `message` says what was wrong; `where` says where.
struct Error {
    ErrorCode code = ErrorCode::Internal;
    std::string message;
    SourceLocation where;

    /// "file:line:col: error[PARSE]: message".
    std::string to_string() const;
};

/// A repair, a loss or a note produced while reading, refining or writing.
struct Diagnostic {
    /// Warning: the input breaks a rule and was read one documented way (a later DEF
    /// shadowing an earlier one, a containerField that does not fit); --strict fails.
    enum class Kind : std::uint8_t { Repair, Loss, Note, Warning };
    Kind kind = Kind::Note;
    std::string message;
    SourceLocation where;

    /// "file:line:col: repair: message" (or loss/note).
    std::string to_string() const;
};

using Diagnostics = std::vector<Diagnostic>;

/// Helper to build an Error in one expression.
inline Error make_error(ErrorCode code, std::string message, SourceLocation where = {}) {
    return Error{code, std::move(message), std::move(where)};
}

/// Either a value or an Error.
template <class T>
class [[nodiscard]] Result {
public:
    Result(T value) : state_(std::in_place_index<0>, std::move(value)) {}      // NOLINT
    Result(Error error) : state_(std::in_place_index<1>, std::move(error)) {}  // NOLINT

    bool has_value() const noexcept { return state_.index() == 0; }
    explicit operator bool() const noexcept { return has_value(); }

    T& value() & { return std::get<0>(state_); }
    const T& value() const& { return std::get<0>(state_); }
    T&& value() && { return std::get<0>(std::move(state_)); }
    T& operator*() & { return value(); }
    const T& operator*() const& { return value(); }
    T* operator->() { return &value(); }
    const T* operator->() const { return &value(); }

    const Error& error() const& { return std::get<1>(state_); }
    Error&& error() && { return std::get<1>(std::move(state_)); }

private:
    std::variant<T, Error> state_;
};

/// Result<void>: success or an Error.
struct Ok {};
using Status = Result<Ok>;

}  // namespace meshpost

/// Propagate an error: `MESHPOST_TRY(status_expr);`
#define MESHPOST_TRY(expr)                                  \
    do {                                                    \
        auto meshpost_try_result_ = (expr);                 \
        if (!meshpost_try_result_) {                        \
            return std::move(meshpost_try_result_).error(); \
        }                                                   \
    } while (false)

#define MESHPOST_CONCAT_INNER_(a, b) a##b
#define MESHPOST_CONCAT_(a, b) MESHPOST_CONCAT_INNER_(a, b)
#define MESHPOST_ASSIGN_OR_RETURN_IMPL_(tmp, lhs, expr) \
    auto tmp = (expr);                                  \
    if (!tmp) {                                         \
        return std::move(tmp).error();                  \
    }                                                   \
    lhs = std::move(tmp).value()

/// `MESHPOST_ASSIGN_OR_RETURN(auto mesh, read(...));`
#define MESHPOST_ASSIGN_OR_RETURN(lhs, expr) \
    MESHPOST_ASSIGN_OR_RETURN_IMPL_(MESHPOST_CONCAT_(meshpost_aor_, __LINE__), lhs, expr)
