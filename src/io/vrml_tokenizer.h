// Tokens of the VRML97 / X3D classic encoding, with line:column and byte offsets.
//
// White space includes commas; '#' starts a comment to the end of the line.
// Numbers are kept as text and converted with std::from_chars (locale-free) by
// the to_* helpers, which reject nan/inf, int32 overflow and fractions where an
// integer is expected. Token lengths are limited (ROBUSTNESS.md V4).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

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
    std::string_view text;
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

/// An LL(1) token stream over text already in memory. `current()` is the
/// lookahead; `advance()` moves on and reports lexical errors.
class Tokenizer {
public:
    /// `line`, `column`, `offset` give where `text[offset]` sits, so a tokenizer
    /// can be restarted in the middle of a file (used to locate an error).
    Tokenizer(std::string_view text, const ReadContext& ctx, std::size_t offset = 0,
              std::uint32_t line = 1, std::uint32_t column = 1);

    const Token& current() const noexcept { return current_; }
    /// Byte offset just past the previous (consumed) token.
    std::size_t previous_end() const noexcept { return previous_end_; }
    std::string_view text() const noexcept { return text_; }
    const ReadContext& context() const noexcept { return ctx_; }

    /// Reads the next token into current(). The first call reads the first token.
    Status advance();

    SourceLocation where(const Token& t) const { return ctx_.at(t.line, t.column); }

private:
    Status scan();
    void skip_space_and_comments();

    std::string_view text_;
    const ReadContext& ctx_;
    std::size_t pos_;
    std::uint32_t line_, column_;
    std::size_t previous_end_ = 0;
    Token current_;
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
