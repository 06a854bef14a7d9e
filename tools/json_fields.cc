#include "tools/json_fields.h"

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

}  // namespace law::tools::experiment
