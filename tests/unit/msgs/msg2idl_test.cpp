// curb_msg2idl: the .msg/.srv -> ROS-style DDS IDL generator, run as the build runs it.
#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>

namespace {

const std::string kTool = std::string(CURB_BINARY_DIR) + "/bin/curb_msg2idl";

std::string Read(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

struct GenResult {
  int exit_code;
  std::string idl;
  std::string err;
};

GenResult Generate(const std::string& pkg, const std::string& name, const std::string& text) {
  const std::string dir = ::testing::TempDir();
  const std::string in = dir + "/" + name;
  const std::string out = dir + "/" + name + ".idl";
  const std::string err = dir + "/" + name + ".err";
  std::ofstream(in) << text;
  std::remove(out.c_str());
  const std::string cmd = kTool + " " + pkg + " " + in + " " + out + " 2> " + err;
  const int rc = std::system(cmd.c_str());
  return {WEXITSTATUS(rc), Read(out), Read(err)};
}

TEST(Msg2Idl, MapsEveryRosConstruct) {
  const GenResult r = Generate("demo_msgs", "Thing.msg",
                         "# A thing.\n\n"
                         "uint8 KIND_A=1\n"
                         "string NAME=\"x#y\"\n"
                         "# The header.\n"
                         "std_msgs/Header header\n"
                         "float64 x_m 1.5  # with a default\n"
                         "int8[] signed_values\n"
                         "uint8[<=4] small\n"
                         "float32[3] triple\n"
                         "string<=8 label\n"
                         "Other other\n"
                         "bool flag\n"
                         "int64 big\n"
                         "uint32 count\n");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.idl.find("#include \"std_msgs/msg/Header.idl\""), std::string::npos) << r.idl;
  EXPECT_NE(r.idl.find("#include \"demo_msgs/msg/Other.idl\""), std::string::npos);
  EXPECT_NE(r.idl.find("module demo_msgs {\n  module msg {\n    module dds_ {"), std::string::npos);
  EXPECT_NE(r.idl.find("module Thing_Constants {"), std::string::npos);
  EXPECT_NE(r.idl.find("const uint8 KIND_A = 1;"), std::string::npos);
  EXPECT_NE(r.idl.find("const string NAME = \"x#y\";"), std::string::npos);
  EXPECT_NE(r.idl.find("struct Thing_ {"), std::string::npos);
  EXPECT_NE(r.idl.find("// The header.\n        std_msgs::msg::dds_::Header_ header;"), std::string::npos) << r.idl;
  EXPECT_NE(r.idl.find("double x_m;"), std::string::npos);
  EXPECT_NE(r.idl.find("sequence<int8> signed_values;"), std::string::npos);
  EXPECT_NE(r.idl.find("sequence<uint8, 4> small;"), std::string::npos);
  EXPECT_NE(r.idl.find("float triple[3];"), std::string::npos);
  EXPECT_NE(r.idl.find("string<8> label;"), std::string::npos);
  EXPECT_NE(r.idl.find("demo_msgs::msg::dds_::Other_ other;"), std::string::npos);
  EXPECT_NE(r.idl.find("boolean flag;"), std::string::npos);
  EXPECT_NE(r.idl.find("long long big;"), std::string::npos);
  EXPECT_NE(r.idl.find("unsigned long count;"), std::string::npos);
}

TEST(Msg2Idl, ServicesBecomeRequestAndResponse) {
  const GenResult r = Generate("demo_msgs", "Ask.srv", "string question\n---\nint32 OK=0\nint32 code\n");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.idl.find("module srv {"), std::string::npos);
  EXPECT_NE(r.idl.find("struct Ask_Request_ {\n        string question;\n      };"), std::string::npos) << r.idl;
  EXPECT_NE(r.idl.find("module Ask_Response_Constants {"), std::string::npos);
  EXPECT_NE(r.idl.find("struct Ask_Response_ {\n        long code;\n      };"), std::string::npos);
}

TEST(Msg2Idl, ErrorsNameFileAndLine) {
  GenResult r = Generate("demo_msgs", "Bad.msg", "float64 ok\nfloat64 BadName\n");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("Bad.msg:2: field name 'BadName' is not lower_snake_case"), std::string::npos) << r.err;
  r = Generate("demo_msgs", "Bad2.msg", "float64 a\nnotatype!! b\n");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("Bad2.msg:2:"), std::string::npos) << r.err;
  r = Generate("demo_msgs", "Bad3.srv", "int32 a\n");
  EXPECT_EQ(r.exit_code, 1);
  EXPECT_NE(r.err.find("exactly one '---'"), std::string::npos) << r.err;
}

// Every field of every curb_msgs .msg file appears, in order and with its mapped type, in the
// IDL the build generated from it.
TEST(Msg2Idl, GeneratedCurbMsgsMatchTheirSources) {
  const std::regex field(R"(^\s*([A-Za-z][A-Za-z0-9_/]*)(\[\])?\s+([a-z][a-z0-9_]*)\s*(#.*)?$)");
  for (const char* name : {"Scene", "ObjectState", "DrivableArea", "MaskSlice", "Verdict", "Health", "Status",
                           "RoadGeometry", "LaneMarking", "TrajectoryPoint", "Trajectory", "Point2"}) {
    const std::string msg = Read(std::string(CURB_SOURCE_DIR) + "/idl/curb_msgs/msg/" + name + ".msg");
    const std::string idl = Read(std::string(CURB_BINARY_DIR) + "/idl/gen/idl/curb_msgs/msg/" + name + ".idl");
    ASSERT_FALSE(msg.empty()) << name;
    ASSERT_FALSE(idl.empty()) << name;
    std::istringstream lines(msg);
    std::string line;
    size_t pos = idl.find("struct " + std::string(name) + "_ {");
    ASSERT_NE(pos, std::string::npos) << name;
    int fields = 0;
    while (std::getline(lines, line)) {
      std::smatch m;
      if (!std::regex_match(line, m, field)) continue;
      ++fields;
      std::string decl = m[3].str();
      decl.insert(decl.begin(), ' ');
      decl.push_back(';');
      const size_t at = idl.find(decl, pos);
      ASSERT_NE(at, std::string::npos) << name << ": field " << m[3] << " missing or out of order";
      pos = at;
    }
    EXPECT_GT(fields, 0) << name;
  }
}

}  // namespace
