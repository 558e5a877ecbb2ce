// curb_msg2idl: turns a ROS 2 interface definition (.msg or .srv) into ROS-style DDS IDL, the
// form rmw implementations put on the wire: module <pkg>::msg::dds_ (or srv::dds_), struct
// <Name>_ (<Name>_Request_ / <Name>_Response_ for services), constants in a module
// <Name>_Constants (<Name>_Request_Constants ...). Comments above a field are carried over.
//
// usage: curb_msg2idl PACKAGE FILE.msg|FILE.srv OUT.idl
//
// Supported: the primitive types of ROS 2 (bool byte char int8..uint64 float32 float64 string
// wstring, bounded strings string<=N), unbounded (T[]), bounded (T[<=N]) and fixed (T[N])
// arrays, nested types (Type of the same package or pkg/Type), constants (TYPE NAME=value) and
// default values (accepted and not emitted: DDS IDL of rmw carries no defaults). Errors name
// the file and line and exit with status 1.
#include <cctype>
#include <cstdio>
#include <fstream>
#include <map>
#include <optional>
#include <regex>
#include <set>
#include <sstream>
#include <string>
#include <vector>

namespace {

struct Field {
  std::string comment;   // preceding comment lines, '\n'-separated, without '#'
  std::string type;      // IDL element type
  std::string name;
  std::string array;     // "", "[]", "[<=N]" or "[N]"
  std::string constant_value;  // set for constants
  bool is_constant = false;
};

struct Message {
  std::string comment;        // leading comment block of the definition
  std::vector<Field> fields;  // in order, constants included
};

struct Context {
  std::string file;
  std::string package;
  std::set<std::string> includes;  // "pkg/msg/Name"
};

[[noreturn]] void Fail(const Context& ctx, int line, const std::string& what) {
  std::fprintf(stderr, "curb_msg2idl: %s:%d: %s\n", ctx.file.c_str(), line, what.c_str());
  std::exit(1);
}

std::string Trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t\r");
  return s.substr(b, e - b + 1);
}

const std::map<std::string, std::string>& Primitives() {
  static const std::map<std::string, std::string> m = {
      {"bool", "boolean"},   {"byte", "octet"},           {"char", "uint8"},
      {"int8", "int8"},      {"uint8", "uint8"},          {"int16", "short"},
      {"uint16", "unsigned short"}, {"int32", "long"},    {"uint32", "unsigned long"},
      {"int64", "long long"}, {"uint64", "unsigned long long"}, {"float32", "float"},
      {"float64", "double"}, {"string", "string"},        {"wstring", "wstring"}};
  return m;
}

// Maps a ROS type token (without array suffix) to an IDL type, recording includes.
std::string MapType(Context& ctx, int line, const std::string& ros_type) {
  static const std::regex bounded_string(R"((w?string)<=(\d+))");
  std::smatch m;
  if (std::regex_match(ros_type, m, bounded_string)) return m[1].str() + "<" + m[2].str() + ">";
  const auto it = Primitives().find(ros_type);
  if (it != Primitives().end()) return it->second;
  static const std::regex nested(R"(([a-z][a-z0-9_]*/)?([A-Z][A-Za-z0-9]*))");
  if (!std::regex_match(ros_type, m, nested)) Fail(ctx, line, "unknown type '" + ros_type + "'");
  std::string pkg = m[1].matched ? m[1].str().substr(0, m[1].length() - 1) : ctx.package;
  const std::string name = m[2].str();
  if (!m[1].matched && name == "Header") pkg = "std_msgs";  // ROS 1 shorthand, as rosidl does
  ctx.includes.insert(pkg + "/msg/" + name);
  return pkg + "::msg::dds_::" + name + "_";
}

Message Parse(Context& ctx, const std::vector<std::pair<int, std::string>>& lines) {
  static const std::regex field_re(
      R"(^([A-Za-z][A-Za-z0-9_/]*(?:<=\d+)?)(\[(?:<=)?\d*\])?\s+([A-Za-z][A-Za-z0-9_]*)\s*(.*)$)");
  static const std::regex field_name_re(R"(^[a-z][a-z0-9]*(_[a-z0-9]+)*$)");
  static const std::regex const_name_re(R"(^[A-Z][A-Z0-9]*(_[A-Z0-9]+)*$)");
  Message msg;
  std::string pending;
  bool header_block = true;
  for (const auto& [num, raw] : lines) {
    std::string text = raw;
    std::string comment;
    // A '#' inside a quoted string constant is not a comment.
    bool in_quote = false;
    for (size_t i = 0; i < text.size(); ++i) {
      if (text[i] == '"' || text[i] == '\'') in_quote = !in_quote;
      if (text[i] == '#' && !in_quote) {
        comment = Trim(text.substr(i + 1));
        text = text.substr(0, i);
        break;
      }
    }
    text = Trim(text);
    if (text.empty()) {
      if (!comment.empty() || Trim(raw).rfind('#', 0) == 0) {
        pending += (pending.empty() ? "" : "\n") + comment;
      } else if (header_block && !pending.empty()) {
        msg.comment = pending;  // a blank line ends the leading comment block
        pending.clear();
        header_block = false;
      } else {
        header_block = false;
      }
      continue;
    }
    header_block = false;
    std::smatch m;
    Field f;
    static const std::regex const_re(R"(^(\S+)\s+([A-Z][A-Z0-9_]*)\s*=(.*)$)");
    if (std::regex_match(text, m, const_re)) {
      const std::string type = m[1].str();
      const std::string name = m[2].str();
      std::string value = Trim(m[3].str());
      if (!std::regex_match(name, const_name_re)) Fail(ctx, num, "constant name '" + name + "' is not UPPER_CASE");
      if (Primitives().count(type) == 0 || type == "wstring")
        Fail(ctx, num, "constant '" + name + "' must have a primitive type, not '" + type + "'");
      f.is_constant = true;
      f.type = Primitives().at(type);
      f.name = name;
      if (type == "string") {
        if (value.size() < 2 || (value.front() != '"' && value.front() != '\'')) value = "\"" + value + "\"";
        if (value.front() == '\'') value = "\"" + value.substr(1, value.size() - 2) + "\"";
      } else if (type == "bool") {
        value = (value == "true" || value == "True" || value == "1") ? "TRUE" : "FALSE";
      }
      f.constant_value = value;
    } else if (std::regex_match(text, m, field_re)) {
      f.type = MapType(ctx, num, m[1].str());
      f.array = m[2].str();
      f.name = m[3].str();
      if (!std::regex_match(f.name, field_name_re))
        Fail(ctx, num, "field name '" + f.name + "' is not lower_snake_case");
      // m[4] is an optional default value: valid in ROS 2, not part of the DDS type.
    } else {
      Fail(ctx, num, "cannot parse '" + text + "'");
    }
    f.comment = pending;
    if (!comment.empty()) f.comment += (f.comment.empty() ? "" : "\n") + comment;
    pending.clear();
    msg.fields.push_back(f);
  }
  return msg;
}

void EmitComment(std::ostringstream& out, const std::string& comment, const std::string& indent) {
  if (comment.empty()) return;
  std::istringstream in(comment);
  std::string line;
  while (std::getline(in, line)) out << indent << "//" << (line.empty() ? "" : " ") << line << "\n";
}

std::string ElementDecl(const Field& f) {
  if (f.array.empty()) return f.type + " " + f.name;
  if (f.array == "[]") return "sequence<" + f.type + "> " + f.name;
  if (f.array.rfind("[<=", 0) == 0) return "sequence<" + f.type + ", " + f.array.substr(3, f.array.size() - 4) + "> " + f.name;
  return f.type + " " + f.name + f.array;
}

void EmitStruct(std::ostringstream& out, const Message& msg, const std::string& struct_name,
                const std::string& indent) {
  bool any_const = false;
  for (const auto& f : msg.fields) any_const |= f.is_constant;
  if (any_const) {
    out << indent << "module " << struct_name.substr(0, struct_name.size() - 1) << "_Constants {\n";
    for (const auto& f : msg.fields) {
      if (!f.is_constant) continue;
      EmitComment(out, f.comment, indent + "  ");
      out << indent << "  const " << f.type << " " << f.name << " = " << f.constant_value << ";\n";
    }
    out << indent << "};\n";
  }
  EmitComment(out, msg.comment, indent);
  out << indent << "struct " << struct_name << " {\n";
  bool any_field = false;
  for (const auto& f : msg.fields) {
    if (f.is_constant) continue;
    any_field = true;
    EmitComment(out, f.comment, indent + "  ");
    out << indent << "  " << ElementDecl(f) << ";\n";
  }
  if (!any_field) out << indent << "  uint8 structure_needs_at_least_one_member;\n";
  out << indent << "};\n";
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 4) {
    std::fprintf(stderr, "usage: curb_msg2idl PACKAGE FILE.msg|FILE.srv OUT.idl\n");
    return 2;
  }
  Context ctx;
  ctx.package = argv[1];
  ctx.file = argv[2];
  const std::string out_path = argv[3];
  std::ifstream in(ctx.file);
  if (!in) {
    std::fprintf(stderr, "curb_msg2idl: cannot open %s\n", ctx.file.c_str());
    return 1;
  }
  const auto slash = ctx.file.find_last_of('/');
  std::string base = ctx.file.substr(slash == std::string::npos ? 0 : slash + 1);
  const auto dot = base.find_last_of('.');
  const std::string ext = base.substr(dot + 1);
  const std::string name = base.substr(0, dot);
  if (ext != "msg" && ext != "srv") {
    std::fprintf(stderr, "curb_msg2idl: %s: expected a .msg or .srv file\n", ctx.file.c_str());
    return 1;
  }
  std::vector<std::vector<std::pair<int, std::string>>> parts(1);
  std::string line;
  int num = 0;
  while (std::getline(in, line)) {
    ++num;
    if (ext == "srv" && Trim(line) == "---") {
      parts.emplace_back();
      continue;
    }
    parts.back().emplace_back(num, line);
  }
  if (ext == "srv" && parts.size() != 2) Fail(ctx, num, "a .srv file needs exactly one '---' separator");
  std::vector<Message> messages;
  for (const auto& p : parts) messages.push_back(Parse(ctx, p));

  std::ostringstream body;
  const std::string kind = ext;
  body << "module " << ctx.package << " {\n  module " << kind << " {\n    module dds_ {\n";
  if (ext == "msg") {
    EmitStruct(body, messages[0], name + "_", "      ");
  } else {
    EmitStruct(body, messages[0], name + "_Request_", "      ");
    EmitStruct(body, messages[1], name + "_Response_", "      ");
  }
  body << "    };\n  };\n};\n";

  std::ostringstream out;
  out << "// Generated by curb_msg2idl from " << base << " (package " << ctx.package
      << "). Do not edit: edit the ." << ext << " file.\n";
  const std::string guard = ctx.package + "__" + kind + "__" + name + "_idl";
  out << "#ifndef " << guard << "\n#define " << guard << "\n\n";
  for (const auto& inc : ctx.includes) {
    if (inc == ctx.package + "/" + kind + "/" + name) continue;
    out << "#include \"" << inc << ".idl\"\n";
  }
  if (!ctx.includes.empty()) out << "\n";
  out << body.str() << "\n#endif\n";

  std::ofstream o(out_path);
  if (!o) {
    std::fprintf(stderr, "curb_msg2idl: cannot write %s\n", out_path.c_str());
    return 1;
  }
  o << out.str();
  return o.good() ? 0 : 1;
}
