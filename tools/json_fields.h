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

}  // namespace law::tools::experiment
