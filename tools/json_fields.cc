#include "tools/json_fields.h"

#include <charconv>
#include <cmath>
#include <cstdlib>
#include <filesystem>

#include "common/core/fileio.h"

namespace law::tools::experiment {

namespace fs = std::filesystem;
using core::Result;
using core::Status;
using json = nlohmann::json;

std::string Shown(const json& v) {
  std::string s = v.dump();
  return s.size() > 60 ? s.substr(0, 57) + "..." : s;
}

Status WrongType(const At& at, const char* expected, const json& v) {
  return Status::InvalidArgument("{}: {}: expected {}, got {}", at.file, at.path, expected, Shown(v));
}

Result<const json*> Get(const json& obj, const At& at, const std::string& key, bool required) {
  auto it = obj.find(key);
  if (it == obj.end() || it->is_null()) {
    if (required)
      return Status::InvalidArgument("{}: {}missing field '{}'", at.file, at.path.empty() ? "" : at.path + ": ", key);
    return static_cast<const json*>(nullptr);
  }
  return &*it;
}

Result<std::string> GetString(const json& obj, const At& at, const std::string& key, bool required) {
  LAW_ASSIGN_OR_RETURN(const json* v, Get(obj, at, key, required));
  if (!v) return std::string();
  if (!v->is_string()) return WrongType(at.Field(key), "a string", *v);
  return v->get<std::string>();
}

Result<int64_t> GetInt(const json& obj, const At& at, const std::string& key, bool required, int64_t dflt) {
  LAW_ASSIGN_OR_RETURN(const json* v, Get(obj, at, key, required));
  if (!v) return dflt;
  if (!v->is_number_integer()) return WrongType(at.Field(key), "an integer", *v);
  return v->get<int64_t>();
}

Result<double> GetNumber(const json& obj, const At& at, const std::string& key, bool required) {
  LAW_ASSIGN_OR_RETURN(const json* v, Get(obj, at, key, required));
  if (!v) return NAN;
  if (!v->is_number()) return WrongType(at.Field(key), "a number", *v);
  return v->get<double>();
}

Result<const json*> GetArray(const json& obj, const At& at, const std::string& key, bool required) {
  LAW_ASSIGN_OR_RETURN(const json* v, Get(obj, at, key, required));
  if (v && !v->is_array()) return WrongType(at.Field(key), "an array", *v);
  return v;
}

Result<json> ParseJsonFile(const std::string& path, const std::string& named_by) {
  if (!fs::is_regular_file(path))
    return named_by.empty() ? Status::NotFound("{}: no such file", path)
                            : Status::NotFound("{}: no such file (named by {})", path, named_by);
  LAW_ASSIGN_OR_RETURN(std::string text, core::ReadMaybeGzip(path));
  json j = json::parse(text, nullptr, /*allow_exceptions=*/false);
  if (j.is_discarded()) return Status::Corruption("{}: not valid JSON", path);
  if (!j.is_object()) return Status::Corruption("{}: expected a JSON object, got {}", path, Shown(j));
  return j;
}

namespace {

// repr(x) of a finite double: the shortest digits that read back as x, fixed
// unless the exponent is below -4 or above 15.
std::string PythonFloat(double x) {
  if (x == 0) return std::signbit(x) ? "-0.0" : "0.0";
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof(buf), x, std::chars_format::scientific);
  const std::string sci(buf, r.ptr);  // [-]d[.ddd]e[+-]XX
  const size_t e = sci.find('e');
  const bool negative = sci[0] == '-';
  std::string digits;
  for (size_t i = negative ? 1 : 0; i < e; ++i)
    if (sci[i] != '.') digits += sci[i];
  const int exp10 = std::atoi(sci.c_str() + e + 1);
  const int point = exp10 + 1;  // x = 0.DIGITS x 10^point
  const int n = static_cast<int>(digits.size());
  std::string out;
  if (negative) out += '-';
  if (point <= -4 || point > 16) {
    out += digits[0];
    if (n > 1) out.append(".").append(digits, 1);
    char exp[16];
    std::snprintf(exp, sizeof(exp), "e%c%02d", exp10 < 0 ? '-' : '+', std::abs(exp10));
    return out.append(exp);
  }
  if (point <= 0) return out.append("0.").append(-point, '0').append(digits);
  if (point < n) return out.append(digits, 0, point).append(".").append(digits, point);
  return out.append(digits).append(point - n, '0').append(".0");
}

void AppendPython(const nlohmann::ordered_json& j, const PythonStyle& style, int level, std::string& out) {
  const bool lines = style.indent >= 0;
  // Before an item (and after the last one: `close`), a new line and its indent.
  auto newline = [&](int depth) {
    if (lines) out.append(1, '\n').append(static_cast<size_t>(depth * style.indent), ' ');
  };
  if (j.is_object() || j.is_array()) {
    const bool object = j.is_object();
    if (j.empty()) {
      out += object ? "{}" : "[]";
      return;
    }
    out += object ? '{' : '[';
    for (auto it = j.begin(); it != j.end(); ++it) {
      if (it != j.begin()) out += lines ? "," : style.item;
      newline(level + 1);
      if (object) out.append(nlohmann::ordered_json(it.key()).dump(-1, ' ', true)).append(style.key);
      AppendPython(*it, style, level + 1, out);
    }
    newline(level);
    out += object ? '}' : ']';
  } else if (j.is_number_float()) {
    const double x = j.get<double>();
    out += std::isfinite(x) ? PythonFloat(x) : "null";
  } else {
    out += j.dump(-1, ' ', /*ensure_ascii=*/true);
  }
}

}  // namespace

std::string PythonJson(const nlohmann::ordered_json& j, const PythonStyle& style) {
  std::string out;
  AppendPython(j, style, 0, out);
  return out;
}

}  // namespace law::tools::experiment
