// Reading the experiment tools' JSON files field by field, each error naming
// the file and the field (e.g. "summary.json: runs[2].seed: expected an integer,
// got \"one\""). Internal to tools/ (law_experiment).
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>

#include "common/core/status.h"

namespace law::tools::experiment {

// Where a value sits: the file and the path of fields inside it.
struct At {
  std::string file;
  std::string path;
  At Field(const std::string& key) const { return {file, path.empty() ? key : path + "." + key}; }
  At Index(size_t i) const { return {file, fmt::format("{}[{}]", path, i)}; }
};

std::string Shown(const nlohmann::json& v);  // at most 60 characters of it
core::Status WrongType(const At& at, const char* expected, const nlohmann::json& v);
// The field, or null when it is absent (or JSON null) and not required.
core::Result<const nlohmann::json*> Get(const nlohmann::json& obj, const At& at, const std::string& key, bool required);
core::Result<std::string> GetString(const nlohmann::json& obj, const At& at, const std::string& key, bool required);
core::Result<int64_t> GetInt(const nlohmann::json& obj, const At& at, const std::string& key, bool required,
                             int64_t dflt = 0);
core::Result<double> GetNumber(const nlohmann::json& obj, const At& at, const std::string& key, bool required);
core::Result<const nlohmann::json*> GetArray(const nlohmann::json& obj, const At& at, const std::string& key,
                                             bool required);
// A JSON object from a file (gzipped or not); `named_by` says who named it, for the error.
core::Result<nlohmann::json> ParseJsonFile(const std::string& path, const std::string& named_by);

// JSON text as Python's json.dumps writes it, for the files the experiment's
// earlier Python tools wrote and its reports quote: ASCII (other characters
// escaped), numbers as Python's repr (the shortest digits that read back the
// same, "1e-05", "2.0"; NaN as null), fields in the object's order. `indent` < 0:
// one line with `item` and `key` between items and after keys (json.dumps'
// separators); else one item a line, indented by `indent` spaces a level.
struct PythonStyle {
  int indent = -1;
  const char* item = ", ";
  const char* key = ": ";
};
std::string PythonJson(const nlohmann::ordered_json& j, const PythonStyle& style = {});

}  // namespace law::tools::experiment
