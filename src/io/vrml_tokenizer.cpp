// VRML97 / X3D classic tokenizer (VRML97 ISO/IEC 14772-1 Annex A lexical rules).
#include "io/vrml_tokenizer.h"

#include <charconv>
#include <cmath>
#include <limits>

namespace meshpost::detail {
namespace {

bool is_space(unsigned char c) noexcept {
    return c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == ',';
}

// Characters that end an identifier or a number (Annex A IdRestChars complement).
bool is_delimiter(unsigned char c) noexcept {
    return c <= 0x20 || c == '"' || c == '#' || c == '\'' || c == ',' || c == '.' || c == '[' ||
           c == '\\' || c == ']' || c == '{' || c == '}' || c == 0x7f;
}

bool is_digit(unsigned char c) noexcept { return c >= '0' && c <= '9'; }

std::string_view strip_plus(std::string_view text) noexcept {
    if (!text.empty() && text[0] == '+') text.remove_prefix(1);
    return text;
}

}  // namespace

Tokenizer::Tokenizer(std::string_view text, const ReadContext& ctx, std::size_t offset,
                     std::uint32_t line, std::uint32_t column)
    : text_(text), ctx_(ctx), pos_(offset), line_(line), column_(column), previous_end_(offset) {
    current_.offset = offset;
    current_.line = line;
    current_.column = column;
}

void Tokenizer::skip_space_and_comments() {
    while (pos_ < text_.size()) {
        const unsigned char c = static_cast<unsigned char>(text_[pos_]);
        if (c == '\n') {
            ++line_;
            column_ = 1;
            ++pos_;
        } else if (is_space(c)) {
            ++column_;
            ++pos_;
        } else if (c == '#') {
            while (pos_ < text_.size() && text_[pos_] != '\n') {
                ++pos_;
                ++column_;
            }
        } else {
            return;
        }
    }
}

Status Tokenizer::advance() {
    previous_end_ = current_.end();
    return scan();
}

Status Tokenizer::scan() {
    skip_space_and_comments();
    Token t;
    t.line = line_;
    t.column = column_;
    t.offset = pos_;
    if (pos_ >= text_.size()) {
        t.kind = TokenKind::End;
        current_ = t;
        return Ok{};
    }
    const unsigned char c = static_cast<unsigned char>(text_[pos_]);
    auto single = [&](TokenKind kind) {
        t.kind = kind;
        t.text = text_.substr(pos_, 1);
        ++pos_;
        ++column_;
        current_ = t;
        return Status(Ok{});
    };
    switch (c) {
        case '{':
            return single(TokenKind::LBrace);
        case '}':
            return single(TokenKind::RBrace);
        case '[':
            return single(TokenKind::LBracket);
        case ']':
            return single(TokenKind::RBracket);
        default:
            break;
    }
    if (c == 0)
        return make_error(ErrorCode::Parse, "NUL byte in the text", ctx_.at(line_, column_));
    if (c < 0x20 || c == 0x7f)
        return make_error(ErrorCode::Parse,
                          "control character " + std::to_string(int(c)) + " in the text",
                          ctx_.at(line_, column_));
    if (c == '"') {
        // Strings may span lines; report an unterminated one at its opening quote.
        std::size_t p = pos_ + 1;
        std::uint32_t line = line_, column = column_ + 1;
        while (p < text_.size() && text_[p] != '"') {
            if (text_[p] == '\\' && p + 1 < text_.size()) {
                ++p;
                ++column;
            }
            if (text_[p] == '\n') {
                ++line;
                column = 0;
            }
            ++p;
            ++column;
            if (p - pos_ > kMaxStringBytes)
                return make_error(
                    ErrorCode::LimitExceeded,
                    "string longer than " + std::to_string(kMaxStringBytes) + " bytes",
                    ctx_.at(t.line, t.column));
        }
        if (p >= text_.size())
            return make_error(ErrorCode::Parse, "unterminated string", ctx_.at(t.line, t.column));
        t.kind = TokenKind::String;
        t.text = text_.substr(pos_, p + 1 - pos_);
        pos_ = p + 1;
        line_ = line;
        column_ = column + 1;
        current_ = t;
        return Ok{};
    }
    const bool starts_number = is_digit(c) || c == '+' || c == '-' ||
                               (c == '.' && pos_ + 1 < text_.size() &&
                                is_digit(static_cast<unsigned char>(text_[pos_ + 1])));
    if (c == '.' && !starts_number) return single(TokenKind::Period);
    if (c == '\'' || c == '\\')
        return make_error(ErrorCode::Parse, std::string("unexpected character '") + char(c) + "'",
                          ctx_.at(line_, column_));
    std::size_t p = pos_ + 1;
    if (starts_number) {
        // A number runs to the next delimiter; '.' belongs to it. Conversion checks it.
        while (p < text_.size()) {
            const unsigned char d = static_cast<unsigned char>(text_[p]);
            if (d != '.' && is_delimiter(d)) break;
            ++p;
            if (p - pos_ > kMaxNumberBytes)
                return make_error(
                    ErrorCode::LimitExceeded,
                    "number longer than " + std::to_string(kMaxNumberBytes) + " bytes",
                    ctx_.at(t.line, t.column));
        }
        t.kind = TokenKind::Number;
    } else {
        while (p < text_.size() && !is_delimiter(static_cast<unsigned char>(text_[p]))) {
            ++p;
            if (p - pos_ > kMaxIdentifierBytes)
                return make_error(
                    ErrorCode::LimitExceeded,
                    "identifier longer than " + std::to_string(kMaxIdentifierBytes) + " bytes",
                    ctx_.at(t.line, t.column));
        }
        t.kind = TokenKind::Identifier;
    }
    t.text = text_.substr(pos_, p - pos_);
    column_ += static_cast<std::uint32_t>(p - pos_);
    pos_ = p;
    current_ = t;
    return Ok{};
}

std::string decode_string(const Token& token) {
    std::string out;
    const std::string_view s =
        token.text.size() >= 2 ? token.text.substr(1, token.text.size() - 2) : std::string_view{};
    out.reserve(s.size());
    for (std::size_t i = 0; i < s.size(); ++i) {
        if (s[i] == '\\' && i + 1 < s.size()) ++i;
        out.push_back(s[i]);
    }
    return out;
}

std::string describe(const Token& token) {
    switch (token.kind) {
        case TokenKind::End:
            return "end of file";
        case TokenKind::String:
            return "a string";
        default:
            break;
    }
    std::string_view t = token.text;
    if (t.size() > 40) t = t.substr(0, 40);
    // Built by append: GCC 12 gives a false -Wrestrict on "'" + std::string(t).
    std::string out(1, '\'');
    out.append(t);
    out.push_back('\'');
    return out;
}

const char* describe(NumberError error) noexcept {
    switch (error) {
        case NumberError::None:
            return "is fine";
        case NumberError::Malformed:
            return "is not a number";
        case NumberError::NotFinite:
            return "is not finite";
        case NumberError::OutOfRange:
            return "is out of range";
        case NumberError::NotInteger:
            return "is not an integer";
    }
    return "is not a number";
}

NumberError parse_float(std::string_view text, float& out) noexcept {
    text = strip_plus(text);
    if (text.empty() || text[0] == '+') return NumberError::Malformed;
    const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), out);
    if (ec == std::errc::result_out_of_range) return NumberError::OutOfRange;
    if (ec != std::errc{} || ptr != text.data() + text.size()) return NumberError::Malformed;
    if (!std::isfinite(out)) return NumberError::NotFinite;
    return NumberError::None;
}

NumberError parse_double(std::string_view text, double& out) noexcept {
    text = strip_plus(text);
    if (text.empty() || text[0] == '+') return NumberError::Malformed;
    const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), out);
    if (ec == std::errc::result_out_of_range) return NumberError::OutOfRange;
    if (ec != std::errc{} || ptr != text.data() + text.size()) return NumberError::Malformed;
    if (!std::isfinite(out)) return NumberError::NotFinite;
    return NumberError::None;
}

NumberError parse_int32(std::string_view text, std::int32_t& out) noexcept {
    bool negative = false;
    if (!text.empty() && (text[0] == '+' || text[0] == '-')) {
        negative = text[0] == '-';
        text.remove_prefix(1);
    }
    int base = 10;
    if (text.size() > 2 && text[0] == '0' && (text[1] == 'x' || text[1] == 'X')) {
        base = 16;
        text.remove_prefix(2);
    }
    if (text.empty() || text[0] == '+' || text[0] == '-') return NumberError::Malformed;
    std::uint64_t v = 0;
    const auto [ptr, ec] = std::from_chars(text.data(), text.data() + text.size(), v, base);
    if (ec == std::errc::result_out_of_range) return NumberError::OutOfRange;
    if (ec != std::errc{}) return NumberError::Malformed;
    if (ptr != text.data() + text.size()) {
        // "1.5" or "1e3" where an integer is expected is a type error, not a typo.
        double d = 0;
        const auto r = std::from_chars(text.data(), text.data() + text.size(), d);
        return (r.ec == std::errc{} && r.ptr == text.data() + text.size()) ? NumberError::NotInteger
                                                                           : NumberError::Malformed;
    }
    const std::uint64_t limit = negative ? std::uint64_t{1} << 31 : (std::uint64_t{1} << 31) - 1;
    // Hex values up to 0xFFFFFFFF are bit patterns (SFImage pixels, colours).
    if (base == 16 && !negative && v <= 0xFFFFFFFFull) {
        out = static_cast<std::int32_t>(static_cast<std::uint32_t>(v));
        return NumberError::None;
    }
    if (v > limit) return NumberError::OutOfRange;
    out = negative ? static_cast<std::int32_t>(-static_cast<std::int64_t>(v))
                   : static_cast<std::int32_t>(v);
    return NumberError::None;
}

namespace {
template <class T, class F>
Result<T> convert(const Token& token, const Tokenizer& tok, F parse, const char* what) {
    if (token.kind != TokenKind::Number)
        return make_error(ErrorCode::Parse,
                          std::string("expected ") + what + ", got " + describe(token),
                          tok.where(token));
    T v{};
    const NumberError e = parse(token.text, v);
    if (e != NumberError::None)
        return make_error(ErrorCode::Parse, describe(token) + " " + describe(e), tok.where(token));
    return v;
}
}  // namespace

Result<float> to_float(const Token& token, const Tokenizer& tok) {
    return convert<float>(token, tok, parse_float, "a number");
}
Result<double> to_double(const Token& token, const Tokenizer& tok) {
    return convert<double>(token, tok, parse_double, "a number");
}
Result<std::int32_t> to_int32(const Token& token, const Tokenizer& tok) {
    return convert<std::int32_t>(token, tok, parse_int32, "an integer");
}

}  // namespace meshpost::detail
