// SPDX-License-Identifier: Apache-2.0
// guard_exceptions (src/core/result_guard.h), the one place where a codec's
// exceptions become an Error: std::bad_alloc is LIMIT with the caller's message,
// another std::exception the caller's code with its prefix and what(), and with no
// prefix such exceptions go on to the caller.
#include "core/result_guard.h"

#include <gtest/gtest.h>

#include <new>
#include <stdexcept>
#include <string>

namespace meshpost::detail {
namespace {

const SourceLocation kAt{"in.drc", 3, 7, 0, false};

TEST(ResultGuard, ValueAndErrorOfTheBodyPassThrough) {
    const Result<int> v = guard_exceptions({.out_of_memory = "oom", .threw = "threw: "}, kAt,
                                           [] { return Result<int>(42); });
    ASSERT_TRUE(v);
    EXPECT_EQ(*v, 42);
    const Result<int> e = guard_exceptions({.out_of_memory = "oom", .threw = "threw: "}, kAt, [] {
        return Result<int>(make_error(ErrorCode::Parse, "bad byte", SourceLocation{"x"}));
    });
    ASSERT_FALSE(e);
    EXPECT_EQ(e.error().code, ErrorCode::Parse);
    EXPECT_EQ(e.error().message, "bad byte");
    EXPECT_EQ(e.error().where.file, "x");
}

TEST(ResultGuard, BadAllocIsLimitWithTheCallersMessageAndPlace) {
    const Status s = guard_exceptions(
        {.out_of_memory = "out of memory while decoding Draco", .threw = "Draco decoder threw: "},
        kAt, []() -> Status { throw std::bad_alloc(); });
    ASSERT_FALSE(s);
    EXPECT_EQ(s.error().code, ErrorCode::LimitExceeded);
    EXPECT_EQ(s.error().to_string(),
              "in.drc:3:7: error[LIMIT]: out of memory while decoding Draco");
}

TEST(ResultGuard, OtherExceptionsGetThePrefixAndTheChosenCode) {
    const Status internal =
        guard_exceptions({.out_of_memory = "oom", .threw = "encoder threw: "}, kAt,
                         []() -> Status { throw std::runtime_error("vector::_M_range_check"); });
    ASSERT_FALSE(internal);
    EXPECT_EQ(internal.error().code, ErrorCode::Internal);
    EXPECT_EQ(internal.error().message, "encoder threw: vector::_M_range_check");
    const Status parse = guard_exceptions(
        {.out_of_memory = "oom", .threw = "glTF decoder failed: ", .threw_code = ErrorCode::Parse},
        kAt, []() -> Status { throw std::out_of_range("key 'x' not found"); });
    ASSERT_FALSE(parse);
    EXPECT_EQ(parse.error().code, ErrorCode::Parse);
    EXPECT_EQ(parse.error().message, "glTF decoder failed: key 'x' not found");
}

TEST(ResultGuard, WithoutAPrefixOnlyBadAllocIsCaught) {
    const auto guarded = [] {
        return guard_exceptions({.out_of_memory = "out of memory while writing"}, kAt,
                                []() -> Status { throw std::logic_error("writer bug"); });
    };
    EXPECT_THROW((void)guarded(), std::logic_error);
    const Status oom = guard_exceptions({.out_of_memory = "out of memory while writing"}, kAt,
                                        []() -> Status { throw std::bad_alloc(); });
    ASSERT_FALSE(oom);
    EXPECT_EQ(oom.error().message, "out of memory while writing");
}

}  // namespace
}  // namespace meshpost::detail
