#include "curb/core/config_reader.hpp"

#include <gtest/gtest.h>

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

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

TEST(ConfigReaderTest, MalformedYaml) {
  Sample s;
  const Status st = Read("horizon_s: [1, 2\n", s);
  EXPECT_EQ(st.code(), StatusCode::kInvalidArgument);
  EXPECT_NE(st.message().find("YAML parse error"), std::string::npos);
}

// Keys() lists a mapping's keys in file order for mappings of writer-chosen names; Sequence()
// reads a list of mappings strictly, naming the element; an unsigned Get refuses a negative.
TEST(ConfigReaderTest, KeysSequencesAndUnsignedValues) {
  auto reader = ConfigReader::FromString(
      "sizes: {b: 2, a: 1}\nfiles:\n  - {name: x, size: 18446744073709551615}\n  - {name: y, size: 3}\n", "t.yaml");
  ASSERT_TRUE(reader.ok()) << reader.status().ToString();
  std::vector<std::string> keys;
  reader->Section("sizes", [&](ConfigReader& m) {
    keys = m.Keys();
    for (const auto& k : keys) {
      int v = 0;
      m.Get(k, v);
    }
  });
  std::vector<std::pair<std::string, std::uint64_t>> files;
  reader->Sequence("files", [&](ConfigReader& f) {
    std::pair<std::string, std::uint64_t> file;
    f.Get("name", file.first);
    f.Get("size", file.second);
    files.push_back(file);
  });
  const Status finished = reader->Finish();
  ASSERT_TRUE(finished.ok()) << finished.ToString();
  EXPECT_EQ(keys, (std::vector<std::string>{"b", "a"}));
  ASSERT_EQ(files.size(), 2u);
  EXPECT_EQ(files[0].second, 18446744073709551615ULL);
  EXPECT_EQ(files[1].first, "y");

  auto negative = ConfigReader::FromString("files:\n  - {name: x, size: -1}\n", "t.yaml");
  ASSERT_TRUE(negative.ok());
  negative->Sequence("files", [&](ConfigReader& f) {
    std::string name;
    std::uint64_t size = 0;
    f.Get("name", name);
    f.Get("size", size);
  });
  EXPECT_FALSE(negative->status().ok());
  EXPECT_NE(negative->Finish().message().find("t.yaml: files[0].size"), std::string::npos)
      << negative->Finish().message();

  auto unknown = ConfigReader::FromString("files:\n  - {name: x, extra: 1}\n", "t.yaml");
  ASSERT_TRUE(unknown.ok());
  unknown->Sequence("files", [&](ConfigReader& f) {
    std::string name;
    f.Get("name", name);
  });
  const Status st = unknown->Finish();
  EXPECT_NE(st.message().find("t.yaml: files[0].extra (line 2): unknown key"), std::string::npos) << st.message();

  auto scalar = ConfigReader::FromString("files: 3\n", "t.yaml");
  ASSERT_TRUE(scalar.ok());
  scalar->Sequence("files", [](ConfigReader&) {});
  EXPECT_NE(scalar->Finish().message().find("expected a list of mappings"), std::string::npos);
}

// status() reports what the Gets recorded so far, without the required and unknown key checks.
TEST(ConfigReaderTest, StatusSoFarIgnoresRequiredAndUnknownKeys) {
  auto reader = ConfigReader::FromString("a: 1\nb: x\n", "t.yaml");
  ASSERT_TRUE(reader.ok());
  int a = 0;
  reader->Require("c");
  reader->Get("a", a);
  EXPECT_TRUE(reader->status().ok());
  int b = 0;
  reader->Get("b", b);
  EXPECT_EQ(reader->status().code(), StatusCode::kInvalidArgument);
  EXPECT_NE(reader->status().message().find("t.yaml: b (line 2)"), std::string::npos) << reader->status().message();
}

}  // namespace
}  // namespace curb
