// SPDX-License-Identifier: Apache-2.0
#include "core/wire.h"

#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace meshpost::detail {

void ByteWriter::u32(std::uint32_t v) {
    for (int i = 0; i < 4; ++i) bytes_.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
}
void ByteWriter::u64(std::uint64_t v) {
    for (int i = 0; i < 8; ++i) bytes_.push_back(static_cast<std::uint8_t>(v >> (8 * i)));
}
void ByteWriter::f64(double v) {
    std::uint64_t bits = 0;
    std::memcpy(&bits, &v, sizeof bits);
    u64(bits);
}
void ByteWriter::str(const std::string& s) {
    u64(s.size());
    raw(s.data(), s.size());
}
void ByteWriter::raw(const void* data, std::size_t size) {
    if (size == 0) return;
    const auto* p = static_cast<const std::uint8_t*>(data);
    bytes_.insert(bytes_.end(), p, p + size);
}

bool ByteReader::raw(void* data, std::size_t size) {
    if (size > bytes_.size() - pos_) return false;
    if (size > 0) std::memcpy(data, bytes_.data() + pos_, size);
    pos_ += size;
    return true;
}
bool ByteReader::u8(std::uint8_t& v) { return raw(&v, 1); }
bool ByteReader::u32(std::uint32_t& v) {
    std::uint8_t b[4];
    if (!raw(b, 4)) return false;
    v = 0;
    for (int i = 0; i < 4; ++i) v |= std::uint32_t{b[i]} << (8 * i);
    return true;
}
bool ByteReader::u64(std::uint64_t& v) {
    std::uint8_t b[8];
    if (!raw(b, 8)) return false;
    v = 0;
    for (int i = 0; i < 8; ++i) v |= std::uint64_t{b[i]} << (8 * i);
    return true;
}
bool ByteReader::f64(double& v) {
    std::uint64_t bits = 0;
    if (!u64(bits)) return false;
    std::memcpy(&v, &bits, sizeof v);
    return true;
}
bool ByteReader::str(std::string& s) {
    std::uint64_t n = 0;
    if (!u64(n) || n > bytes_.size() - pos_) return false;
    s.resize(static_cast<std::size_t>(n));
    return raw(s.data(), s.size());
}

bool write_all(int fd, const std::vector<std::uint8_t>& bytes) {
    std::size_t done = 0;
    while (done < bytes.size()) {
        const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
        if (n < 0 && errno == EINTR) continue;
        if (n <= 0) return false;
        done += static_cast<std::size_t>(n);
    }
    return true;
}

bool read_whole(int fd, std::vector<std::uint8_t>& out) {
    struct stat st {};
    if (fstat(fd, &st) != 0 || st.st_size < 0) return false;
    out.resize(static_cast<std::size_t>(st.st_size));
    std::size_t done = 0;
    while (done < out.size()) {
        const ssize_t n =
            ::pread(fd, out.data() + done, out.size() - done, static_cast<off_t>(done));
        if (n < 0 && errno == EINTR) continue;
        if (n <= 0) return false;
        done += static_cast<std::size_t>(n);
    }
    return true;
}

void write_location(ByteWriter& w, const SourceLocation& l) {
    w.str(l.file);
    w.u32(l.line);
    w.u32(l.column);
    w.u64(l.byte_offset);
    w.u8(l.has_byte_offset ? 1 : 0);
}

bool read_location(ByteReader& r, SourceLocation& l) {
    std::uint8_t has = 0;
    if (!r.str(l.file) || !r.u32(l.line) || !r.u32(l.column) || !r.u64(l.byte_offset) || !r.u8(has))
        return false;
    l.has_byte_offset = has != 0;
    return true;
}

void write_error(ByteWriter& w, const Error& e) {
    w.u8(static_cast<std::uint8_t>(e.code));
    w.str(e.message);
    write_location(w, e.where);
}

bool read_error(ByteReader& r, Error& e) {
    std::uint8_t code = 0;
    if (!r.u8(code) || code > static_cast<std::uint8_t>(ErrorCode::Internal) || !r.str(e.message) ||
        !read_location(r, e.where))
        return false;
    e.code = static_cast<ErrorCode>(code);
    return true;
}

void write_diagnostics(ByteWriter& w, const Diagnostics& diagnostics) {
    w.u64(diagnostics.size());
    for (const Diagnostic& d : diagnostics) {
        w.u8(static_cast<std::uint8_t>(d.kind));
        w.str(d.message);
        write_location(w, d.where);
    }
}

bool read_diagnostics(ByteReader& r, Diagnostics& out) {
    std::uint64_t count = 0;
    if (!r.u64(count)) return false;
    for (std::uint64_t i = 0; i < count; ++i) {
        Diagnostic d;
        std::uint8_t kind = 0;
        if (!r.u8(kind) || kind > static_cast<std::uint8_t>(Diagnostic::Kind::Warning) ||
            !r.str(d.message) || !read_location(r, d.where))
            return false;
        d.kind = static_cast<Diagnostic::Kind>(kind);
        out.push_back(std::move(d));
    }
    return true;
}

}  // namespace meshpost::detail
