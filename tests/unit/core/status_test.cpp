#include "curb/core/status.hpp"

#include <gtest/gtest.h>

#include <string>

namespace curb {
namespace {

TEST(StatusTest, CodesHaveGrpcNumbersAndNames) {
  EXPECT_EQ(static_cast<int>(StatusCode::kInvalidArgument), 3);
  EXPECT_EQ(static_cast<int>(StatusCode::kDeadlineExceeded), 4);
  EXPECT_EQ(static_cast<int>(StatusCode::kResourceExhausted), 8);
  EXPECT_EQ(static_cast<int>(StatusCode::kFailedPrecondition), 9);
  EXPECT_EQ(static_cast<int>(StatusCode::kInternal), 13);
  EXPECT_EQ(static_cast<int>(StatusCode::kUnavailable), 14);
  for (int i = 0; i <= 15; ++i) {
    const auto code = static_cast<StatusCode>(i);
    EXPECT_EQ(StatusCodeFromName(StatusCodeName(code)), code);
    EXPECT_EQ(StatusCodeFromInt(i), code);
  }
  EXPECT_EQ(StatusCodeFromInt(99), StatusCode::kUnknown);
  EXPECT_FALSE(StatusCodeFromName("NOPE").has_value());
}

TEST(StatusTest, ToStringAndContext) {
  EXPECT_EQ(Status::Ok().ToString(), "OK");
  const Status s = InvalidArgumentError("row 3: bad").WithContext("file.csv");
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(s.ToString(), "INVALID_ARGUMENT: file.csv: row 3: bad");
}

Result<int> Half(int v) {
  if (v % 2 != 0) return InvalidArgumentError("odd");
  return v / 2;
}

Result<int> Quarter(int v) {
  CURB_ASSIGN_OR_RETURN(const int half, Half(v));
  CURB_ASSIGN_OR_RETURN(const int quarter, Half(half));
  return quarter;
}

TEST(ResultTest, PropagatesValuesAndErrors) {
  EXPECT_EQ(*Quarter(8), 2);
  const auto r = Quarter(6);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), StatusCode::kInvalidArgument);
  const Result<int> from_ok(Status::Ok());
  EXPECT_EQ(from_ok.status().code(), StatusCode::kInternal);
}

// The context-adding forms: the message gains "context: " in front, the code is kept, and the
// context expression is evaluated only on error.
Result<int> QuarterIn(const std::string& where, int v, int* contexts_built) {
  const auto context = [&] {
    ++*contexts_built;
    return where + ": quarter of " + std::to_string(v);
  };
  CURB_ASSIGN_OR_RETURN_CTX(const int half, Half(v), context());
  CURB_ASSIGN_OR_RETURN_CTX(const int quarter, Half(half), context());
  return quarter;
}

Status CheckEven(int v, int* contexts_built) {
  CURB_RETURN_IF_ERROR_CTX(Half(v).status(), (++*contexts_built, "value " + std::to_string(v)));
  return Status::Ok();
}

TEST(ResultTest, ContextMacrosPrefixTheMessageAndKeepTheCode) {
  int built = 0;
  EXPECT_EQ(*QuarterIn("a.csv", 8, &built), 2);
  EXPECT_TRUE(CheckEven(4, &built).ok());
  EXPECT_EQ(built, 0);

  const auto r = QuarterIn("a.csv", 6, &built);
  ASSERT_FALSE(r.ok());
  EXPECT_EQ(r.status().code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(r.status().message(), "a.csv: quarter of 6: odd");
  EXPECT_EQ(built, 1);

  const Status st = CheckEven(3, &built);
  EXPECT_EQ(st, InvalidArgumentError("value 3: odd"));
  EXPECT_EQ(built, 2);

  // The same as the hand-written form it replaces.
  const Result<int> odd = Half(5);
  EXPECT_EQ(st.code(), odd.status().WithContext("value 3").code());
}

}  // namespace
}  // namespace curb
