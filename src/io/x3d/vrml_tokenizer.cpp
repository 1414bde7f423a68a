// SPDX-License-Identifier: Apache-2.0
// VRML97 / X3D classic tokenizer (VRML97 ISO/IEC 14772-1 Annex A lexical rules).
#include "io/x3d/vrml_tokenizer.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstring>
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
    : text_(text),
      bytes_read_(text.size()),
      ctx_(ctx),
      pos_(offset),
      line_(line),
      column_(column),
      previous_end_(offset) {
    current_.offset = offset;
    current_.line = line;
    current_.column = column;
}

Tokenizer::Tokenizer(ByteSource& source, const ReadContext& ctx, std::size_t window_bytes,
                     std::size_t offset, std::uint32_t line, std::uint32_t column)
    : ctx_(ctx), pos_(0), line_(line), column_(column), previous_end_(offset) {
    current_.offset = offset;
    current_.line = line;
    current_.column = column;
    if (const auto whole = source.whole()) {
        text_ = *whole;
        bytes_read_ = text_.size();
        pos_ = offset;
        return;
    }
    source_ = &source;
    eof_ = false;
    window_step_ = std::max<std::size_t>(window_bytes, 1);
    window_.resize(window_step_);
    max_window_ = window_.size();
    text_ = std::string_view(window_.data(), window_.size()).substr(0, 0);  // empty, in the window
    init_ = skip_to(offset);
}

bool Tokenizer::refill(std::size_t keep) {
    if (!source_ || eof_) return false;
    // Captures take the bytes that are about to leave the window.
    std::size_t captured = 0;
    for (Capture& c : captures_) {
        const std::size_t have = c.mark + c.text.size();
        if (have < keep) c.text.append(text_.data() + (have - base_), keep - have);
        captured += c.text.size();
    }
    max_captured_ = std::max(max_captured_, captured);
    const std::size_t drop = keep - base_;
    const std::size_t kept = text_.size() - drop;
    if (drop > 0 && kept > 0) std::memmove(window_.data(), window_.data() + drop, kept);
    base_ = keep;
    // A token longer than half the window doubles it, so re-scanning a long
    // token after each refill stays linear overall.
    if (kept > window_.size() / 2) {
        window_.resize(window_.size() * 2);
        max_window_ = std::max(max_window_, window_.size());
    }
    auto got = source_->read(std::span<char>(window_.data() + kept, window_.size() - kept));
    std::size_t n = 0;
    if (!got) {
        source_error_ = std::move(got).error();
        has_source_error_ = true;
        eof_ = true;
    } else {
        n = *got;
        if (n == 0) eof_ = true;
    }
    bytes_read_ += n;
    text_ = std::string_view(window_.data(), kept + n);
    return n > 0;
}

Error Tokenizer::fail_source() const {
    Error e = source_error_;
    if (e.where.file.empty()) e.where.file = ctx_.name;
    return e;
}

Status Tokenizer::skip_to(std::size_t offset) {
    while (base_ + text_.size() < offset) {
        if (!refill(base_ + text_.size())) {
            if (has_source_error_) return fail_source();
            return make_error(ErrorCode::Internal, "input ends before the offset to re-read",
                              ctx_.at());
        }
    }
    pos_ = offset;
    return Ok{};
}

std::uint32_t Tokenizer::begin_capture() {
    const std::uint32_t id = next_capture_++;
    captures_.push_back(Capture{id, current_.offset, {}});
    return id;
}

bool Tokenizer::end_capture(std::uint32_t id, std::size_t end, std::string& out) {
    for (auto it = captures_.begin(); it != captures_.end(); ++it) {
        if (it->id != id) continue;
        Capture c = std::move(*it);
        captures_.erase(it);
        const std::size_t have = c.mark + c.text.size();
        end = std::max(end, c.mark);
        if (end <= have) {
            c.text.resize(end - c.mark);
        } else {
            c.text.append(text_.data() + (have - base_), end - have);
        }
        out = std::move(c.text);
        return true;
    }
    return false;
}

void Tokenizer::cancel_capture(std::uint32_t id) noexcept {
    for (auto it = captures_.begin(); it != captures_.end(); ++it) {
        if (it->id == id) {
            captures_.erase(it);
            return;
        }
    }
}

bool Tokenizer::is_capturing(std::uint32_t id) const noexcept {
    for (const Capture& c : captures_)
        if (c.id == id) return true;
    return false;
}

Status Tokenizer::skip_space_and_comments() {
    bool in_comment = false;
    bool in_block = false;
    std::uint32_t block_line = 0, block_column = 0;
    std::size_t block_start = 0;
    for (;;) {
        std::size_t i = pos_ - base_;
        const std::size_t n = text_.size();
        const char* const d = text_.data();
        bool need_more = false;
        while (i < n) {
            if (in_block) {
                // Up to "*/#"; the last two bytes may start it, so they are kept for a refill.
                if (d[i] == '*' && (i + 2 >= n) && !eof_) {
                    need_more = true;
                    break;
                }
                if (d[i] == '*' && i + 2 < n && d[i + 1] == '/' && d[i + 2] == '#') {
                    in_block = false;
                    i += 3;
                    column_ += 3;
                    continue;
                }
                if (d[i] == '\n') {
                    ++line_;
                    column_ = 1;
                } else {
                    ++column_;
                }
                ++i;
                continue;
            }
            if (in_comment) {
                const void* nl = std::memchr(d + i, '\n', n - i);
                const std::size_t stop =
                    nl ? static_cast<std::size_t>(static_cast<const char*>(nl) - d) : n;
                column_ += static_cast<std::uint32_t>(stop - i);
                i = stop;
                if (nl) in_comment = false;
                continue;
            }
            const unsigned char c = static_cast<unsigned char>(d[i]);
            if (c == '\n') {
                ++line_;
                column_ = 1;
                ++i;
            } else if (is_space(c)) {
                ++column_;
                ++i;
            } else if (c == '#') {
                if (block_comments_ && i + 2 >= n && !eof_) {
                    need_more = true;  // "#/*" may straddle the window's end
                    break;
                }
                if (block_comments_ && i + 2 < n && d[i + 1] == '/' && d[i + 2] == '*') {
                    in_block = true;
                    block_line = line_;
                    block_column = column_;
                    block_start = base_ + i;
                    i += 3;
                    column_ += 3;
                } else {
                    in_comment = true;
                }
            } else {
                pos_ = base_ + i;
                return Ok{};
            }
        }
        pos_ = base_ + i;
        if (!refill(pos_)) {
            if (has_source_error_) return fail_source();
            if (in_block)
                return make_error(
                    ErrorCode::Parse, "block comment '#/*' is never closed by '*/#'",
                    SourceLocation{ctx_.name, block_line, block_column, block_start, true});
            if (need_more) continue;  // at the end now: look at the last bytes again
            return Ok{};
        }
    }
}

Status Tokenizer::advance() {
    if (!init_) return init_;
    previous_end_ = current_.end();
    return scan();
}

Status Tokenizer::scan() {
    MESHPOST_TRY(skip_space_and_comments());
    for (;;) {
        const std::size_t start = pos_;
        const std::size_t i = start - base_;
        const std::size_t n = text_.size();
        // Past the window's end with more input to come: refill from `start`, re-scan.
        const bool more = !eof_;
        Token& t = current_;
        t.line = line_;
        t.column = column_;
        t.offset = start;
        auto loc = [&](std::uint32_t line, std::uint32_t column, std::size_t offset) {
            return SourceLocation{ctx_.name, line, column, offset, true};
        };
        auto need_more = [&]() -> Result<bool> {
            if (refill(start)) return true;
            if (has_source_error_) return fail_source();
            return true;  // now at the end: scan once more with eof_ set
        };
        if (i >= n) {
            t.kind = TokenKind::End;
            t.text.clear();
            return Ok{};
        }
        const unsigned char c = static_cast<unsigned char>(text_[i]);
        auto single = [&](TokenKind kind) {
            t.kind = kind;
            t.text.assign(1, static_cast<char>(c));
            ++pos_;
            ++column_;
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
            return make_error(ErrorCode::Parse, "NUL byte in the text", loc(line_, column_, start));
        if (c < 0x20 || c == 0x7f)
            return make_error(ErrorCode::Parse,
                              "control character " + std::to_string(int(c)) + " in the text",
                              loc(line_, column_, start));
        if (c == '"') {
            // Strings may span lines; report an unterminated one at its opening quote.
            std::size_t p = i + 1;
            std::uint32_t line = line_, column = column_ + 1;
            bool cut = false;
            while (p < n && text_[p] != '"') {
                if (text_[p] == '\\') {
                    if (p + 1 >= n && more) {
                        cut = true;
                        break;
                    }
                    if (p + 1 < n) {
                        ++p;
                        ++column;
                    }
                }
                if (text_[p] == '\n') {
                    ++line;
                    column = 0;
                }
                ++p;
                ++column;
                if (p - i > kMaxStringBytes)
                    return make_error(
                        ErrorCode::LimitExceeded,
                        "string longer than " + std::to_string(kMaxStringBytes) + " bytes",
                        loc(t.line, t.column, start));
            }
            if (cut || (p >= n && more)) {
                MESHPOST_TRY(need_more());
                continue;
            }
            if (p >= n)
                return make_error(ErrorCode::Parse, "unterminated string",
                                  loc(t.line, t.column, start));
            t.kind = TokenKind::String;
            t.text.assign(text_.data() + i, p + 1 - i);
            pos_ = base_ + p + 1;
            line_ = line;
            column_ = column + 1;
            return Ok{};
        }
        if (c == '.' && i + 1 >= n && more) {
            MESHPOST_TRY(need_more());
            continue;
        }
        const bool starts_number =
            is_digit(c) || c == '+' || c == '-' ||
            (c == '.' && i + 1 < n && is_digit(static_cast<unsigned char>(text_[i + 1])));
        if (c == '.' && !starts_number) return single(TokenKind::Period);
        if (c == '\'' || c == '\\')
            return make_error(ErrorCode::Parse,
                              std::string("unexpected character '") + char(c) + "'",
                              loc(line_, column_, start));
        std::size_t p = i + 1;
        if (starts_number) {
            // A number runs to the next delimiter; '.' belongs to it. Conversion checks it.
            while (p < n) {
                const unsigned char d = static_cast<unsigned char>(text_[p]);
                if (d != '.' && is_delimiter(d)) break;
                ++p;
                if (p - i > kMaxNumberBytes)
                    return make_error(
                        ErrorCode::LimitExceeded,
                        "number longer than " + std::to_string(kMaxNumberBytes) + " bytes",
                        loc(t.line, t.column, start));
            }
            t.kind = TokenKind::Number;
        } else {
            while (p < n && !is_delimiter(static_cast<unsigned char>(text_[p]))) {
                ++p;
                if (p - i > kMaxIdentifierBytes)
                    return make_error(
                        ErrorCode::LimitExceeded,
                        "identifier longer than " + std::to_string(kMaxIdentifierBytes) + " bytes",
                        loc(t.line, t.column, start));
            }
            t.kind = TokenKind::Identifier;
        }
        if (p >= n && more) {
            MESHPOST_TRY(need_more());
            continue;
        }
        t.text.assign(text_.data() + i, p - i);
        column_ += static_cast<std::uint32_t>(p - i);
        pos_ = base_ + p;
        return Ok{};
    }
}

std::string decode_string(const Token& token) {
    std::string out;
    const std::string_view text = token.text;
    const std::string_view s =
        text.size() >= 2 ? text.substr(1, text.size() - 2) : std::string_view{};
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
