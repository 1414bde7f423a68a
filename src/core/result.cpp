// SPDX-License-Identifier: Apache-2.0
#include "meshpost/result.h"

namespace meshpost {

const char* to_string(ErrorCode code) noexcept {
    switch (code) {
        case ErrorCode::Io:
            return "IO";
        case ErrorCode::Parse:
            return "PARSE";
        case ErrorCode::Unsupported:
            return "UNSUPPORTED";
        case ErrorCode::InvalidMesh:
            return "INVALID_MESH";
        case ErrorCode::LimitExceeded:
            return "LIMIT";
        case ErrorCode::Usage:
            return "USAGE";
        case ErrorCode::Internal:
            return "INTERNAL";
    }
    return "INTERNAL";
}

std::string SourceLocation::to_string() const {
    std::string out = file;
    if (line != 0) {
        out += ':';
        out += std::to_string(line);
        if (column != 0) {
            out += ':';
            out += std::to_string(column);
        }
    } else if (has_byte_offset) {
        out += "@byte ";
        out += std::to_string(byte_offset);
    }
    return out;
}

std::string Error::to_string() const {
    std::string out = where.to_string();
    if (!out.empty()) out += ": ";
    out += "error[";
    out += meshpost::to_string(code);
    out += "]: ";
    out += message;
    return out;
}

std::string Diagnostic::to_string() const {
    std::string out = where.to_string();
    if (!out.empty()) out += ": ";
    switch (kind) {
        case Kind::Repair:
            out += "repair: ";
            break;
        case Kind::Loss:
            out += "warning: ";
            break;
        case Kind::Note:
            out += "note: ";
            break;
        case Kind::Warning:
            out += "warning: ";
            break;
    }
    out += message;
    return out;
}

}  // namespace meshpost
