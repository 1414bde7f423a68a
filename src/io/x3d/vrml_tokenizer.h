// SPDX-License-Identifier: Apache-2.0
// Tokens of the VRML97 / X3D classic encoding, with line:column and byte offsets.
//
// White space includes commas; '#' starts a comment to the end of the line.
// Numbers are kept as text and converted with std::from_chars (locale-free) by
// the to_* helpers, which reject nan/inf, int32 overflow and fractions where an
// integer is expected. Token lengths are limited (ROBUSTNESS.md V4).
//
// The input is either text already in memory or a ByteSource read through a
// sliding window: bytes before the current token are dropped as the window
// moves, so memory stays bounded by the window (plus the longest token). Token
// text is copied into the Token, so a Token stays valid after advance().
// Passthrough text is kept with captures: begin_capture() marks the current
// token, and the bytes from there are collected as the window slides past them.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "io/bytes/byte_source.h"
#include "io/formats.h"

namespace meshpost::detail {

enum class TokenKind : std::uint8_t {
    End,         ///< end of input
    Identifier,  ///< node type, field name, DEF/USE/TRUE/... (VRML97 Annex A Id)
    Number,      ///< starts with a digit, '+', '-' or '.'+digit; converted on demand
    String,      ///< "...", text includes the quotes; see decode_string
    LBrace,
    RBrace,
    LBracket,
    RBracket,
    Period,  ///< '.' in ROUTE and IMPORT statements
};

struct Token {
    TokenKind kind = TokenKind::End;
    std::string text;  ///< the raw bytes of the token
    std::uint32_t line = 1;
    std::uint32_t column = 1;
    std::size_t offset = 0;  ///< byte offset of the first character
    std::size_t end() const noexcept { return offset + text.size(); }
    bool is(std::string_view identifier) const noexcept {
        return kind == TokenKind::Identifier && text == identifier;
    }
};

/// Token length limits (ROBUSTNESS.md: identifier / string / number).
inline constexpr std::size_t kMaxIdentifierBytes = 64u << 10;
inline constexpr std::size_t kMaxStringBytes = 16u << 20;
inline constexpr std::size_t kMaxNumberBytes = 256;

/// Default window of a streaming tokenizer.
inline constexpr std::size_t kDefaultWindowBytes = 64u << 10;

/// An LL(1) token stream. `current()` is the lookahead; `advance()` moves on and
/// reports lexical errors (and errors of the byte source).
class Tokenizer {
public:
    /// Over text in memory. `line`, `column`, `offset` give where `text[offset]`
    /// sits, so a tokenizer can be restarted in the middle of a file.
    Tokenizer(std::string_view text, const ReadContext& ctx, std::size_t offset = 0,
              std::uint32_t line = 1, std::uint32_t column = 1);
    /// Over a byte source through a window of `window_bytes` (at least 1); uses
    /// the source's bytes directly when it has them all in memory. Offsets count
    /// from the first byte the source yields. With `offset` > 0 the bytes before
    /// it are read and dropped first, and `line`/`column` say where it sits.
    Tokenizer(ByteSource& source, const ReadContext& ctx,
              std::size_t window_bytes = kDefaultWindowBytes, std::size_t offset = 0,
              std::uint32_t line = 1, std::uint32_t column = 1);
    Tokenizer(const Tokenizer&) = delete;
    Tokenizer& operator=(const Tokenizer&) = delete;

    const Token& current() const noexcept { return current_; }
    /// Byte offset just past the previous (consumed) token.
    std::size_t previous_end() const noexcept { return previous_end_; }
    const ReadContext& context() const noexcept { return ctx_; }

    /// Reads the next token into current(). The first call reads the first token.
    Status advance();

    /// Where a token is: line:column and its byte offset.
    SourceLocation where(const Token& t) const {
        return SourceLocation{ctx_.name, t.line, t.column, t.offset, true};
    }

    /// Starts collecting the source text from the current token on; returns an id
    /// for end_capture / cancel_capture. Captures may nest and overlap.
    std::uint32_t begin_capture();
    /// The text from the capture's mark to `end` (an offset at or after the mark,
    /// at most current().offset); ends the capture. False if it was cancelled.
    bool end_capture(std::uint32_t id, std::size_t end, std::string& out);
    /// Drops a capture and what it collected (no-op if it has ended).
    void cancel_capture(std::uint32_t id) noexcept;
    bool is_capturing(std::uint32_t id) const noexcept;

    /// X3D classic (ISO/IEC 19776-2 3.3) block comments `#/* ... */#`; VRML97 has none
    /// (there `#/*` is an ordinary comment to the end of the line).
    void set_block_comments(bool on) noexcept { block_comments_ = on; }
    /// Bytes taken from the source so far (streaming; the text size in memory).
    std::uint64_t bytes_read() const noexcept { return bytes_read_; }
    /// Largest window buffer held so far (0 when reading from memory).
    std::size_t max_window_bytes() const noexcept { return max_window_; }
    /// Most bytes held by captures at once, measured as the window slides.
    std::size_t max_captured_bytes() const noexcept { return max_captured_; }

private:
    struct Capture {
        std::uint32_t id;
        std::size_t mark;  // absolute offset of its first byte
        std::string text;  // bytes [mark, mark + text.size()) collected so far
    };

    Status scan();
    Status skip_space_and_comments();
    Error fail_source() const;
    // Drops bytes before `keep` (absolute) and reads more; false at the end of input.
    bool refill(std::size_t keep);
    Status skip_to(std::size_t offset);

    std::string_view text_;  // the bytes in memory: absolute [base_, base_ + text_.size())
    std::size_t base_ = 0;
    ByteSource* source_ = nullptr;
    std::vector<char> window_;
    std::size_t window_step_ = 0;
    bool eof_ = true;
    Error source_error_;
    bool has_source_error_ = false;
    std::uint64_t bytes_read_ = 0;
    std::size_t max_window_ = 0;
    std::size_t max_captured_ = 0;
    std::vector<Capture> captures_;
    std::uint32_t next_capture_ = 0;

    const ReadContext& ctx_;
    std::size_t pos_;  // absolute
    std::uint32_t line_, column_;
    std::size_t previous_end_ = 0;
    Token current_;
    Status init_ = Ok{};
    bool block_comments_ = false;
};

/// The contents of a String token with \" and \\ unescaped.
std::string decode_string(const Token& token);

/// Printable form of a token for messages: `'foo'`, `end of file`, `"..."`.
std::string describe(const Token& token);

/// Number conversions; errors name the token and its location.
Result<float> to_float(const Token& token, const Tokenizer& tok);
Result<double> to_double(const Token& token, const Tokenizer& tok);
Result<std::int32_t> to_int32(const Token& token, const Tokenizer& tok);

/// The same conversions on bare text (X3D XML attributes).
enum class NumberError : std::uint8_t { None, Malformed, NotFinite, OutOfRange, NotInteger };
NumberError parse_float(std::string_view text, float& out) noexcept;
NumberError parse_double(std::string_view text, double& out) noexcept;
NumberError parse_int32(std::string_view text, std::int32_t& out) noexcept;
/// "is not a number", "is not finite", ... for messages.
const char* describe(NumberError error) noexcept;

}  // namespace meshpost::detail
