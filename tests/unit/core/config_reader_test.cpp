#include "curb/core/config_reader.hpp"

#include <gtest/gtest.h>

namespace curb {
namespace {

struct Sample {
  double horizon_s = 5.0;
  int threads = 1;
  std::string backend = "rule_based";
  double inner_m = 1.0;
};

Status Read(const std::string& text, Sample& s) {
  CURB_ASSIGN_OR_RETURN(auto reader, ConfigReader::FromString(text, "test.yaml"));
  reader.Get("horizon_s", s.horizon_s, 0.5, 20.0);
  reader.Get("threads", s.threads, 1, 64);
  reader.GetEnum("backend", s.backend, {"learned", "rule_based"});
  reader.Section("nested", [&](ConfigReader& n) { n.Get("inner_m", s.inner_m, 0.0, 10.0); });
  return reader.Finish();
}

TEST(ConfigReaderTest, ReadsValuesAndKeepsDefaults) {
  Sample s;
  ASSERT_TRUE(Read("horizon_s: 4.0\nnested: {inner_m: 2.5}\n", s).ok());
  EXPECT_DOUBLE_EQ(s.horizon_s, 4.0);
  EXPECT_DOUBLE_EQ(s.inner_m, 2.5);
  EXPECT_EQ(s.threads, 1);
}

TEST(ConfigReaderTest, UnknownKeyNamesKeyAndLine) {
  Sample s;
  const Status st = Read("horizon_s: 4.0\nhorizon: 3\n", s);
  EXPECT_EQ(st.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(st.message().find("test.yaml: horizon (line 2): unknown key"), std::string::npos) << st.message();
}

TEST(ConfigReaderTest, NestedUnknownKeyHasFullPath) {
  Sample s;
  const Status st = Read("nested: {inner_m: 1, extra: 2}\n", s);
  EXPECT_NE(st.message().find("nested.extra"), std::string::npos) << st.message();
}

TEST(ConfigReaderTest, OutOfRangeAndWrongTypeAreErrors) {
  Sample s;
  Status st = Read("threads: 0\n", s);
  EXPECT_NE(st.message().find("threads"), std::string::npos);
  EXPECT_NE(st.message().find("out of range"), std::string::npos);
  st = Read("horizon_s: fast\n", s);
  EXPECT_NE(st.message().find("expected a number"), std::string::npos) << st.message();
  st = Read("horizon_s: .nan\n", s);
  EXPECT_NE(st.message().find("finite"), std::string::npos) << st.message();
  st = Read("backend: neural\n", s);
  EXPECT_NE(st.message().find("not one of"), std::string::npos) << st.message();
  EXPECT_EQ(s.backend, "rule_based");
}

TEST(ConfigReaderTest, MalformedYamlAndMissingFile) {
  Sample s;
  const Status st = Read("horizon_s: [1, 2\n", s);
  EXPECT_EQ(st.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(st.message().find("YAML parse error"), std::string::npos);
  const auto missing = ConfigReader::FromFile("/nonexistent/curb.yaml");
  EXPECT_EQ(missing.status().code(), StatusCode::kNotFound);
}

}  // namespace
}  // namespace curb
