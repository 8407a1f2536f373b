// A JSON Schema check for the subset of draft 2020-12 that
// docs/report-schema.json uses: type (one or a list), enum, required,
// properties, items, minimum, maximum, minItems, maxItems, pattern. Debian 12
// packages no C++ JSON Schema validator, so tests use this; keywords outside
// the subset are refused, so the schema cannot silently grow past it.
#pragma once

#include <nlohmann/json.hpp>
#include <regex>
#include <set>
#include <string>
#include <vector>

namespace nfp::testing_support {

inline bool JsonHasType(const nlohmann::json& v, const std::string& type) {
  if (type == "object") return v.is_object();
  if (type == "array") return v.is_array();
  if (type == "string") return v.is_string();
  if (type == "boolean") return v.is_boolean();
  if (type == "null") return v.is_null();
  if (type == "integer") return v.is_number_integer() || (v.is_number_float() && v.get<double>() == static_cast<int64_t>(v.get<double>()));
  if (type == "number") return v.is_number();
  return false;
}

// Appends to `errors` one line per violation, each naming the JSON pointer.
inline void CheckJsonSchema(const nlohmann::json& schema, const nlohmann::json& v, const std::string& where,
                            std::vector<std::string>* errors) {
  static const std::set<std::string> kKnown = {"$schema", "$id", "title", "description", "type", "enum", "required",
                                               "properties", "items", "minimum", "maximum", "minItems", "maxItems",
                                               "pattern", "additionalProperties"};
  for (const auto& [key, value] : schema.items()) {
    if (!kKnown.count(key)) errors->push_back(where + ": schema keyword '" + key + "' is outside the checked subset");
  }
  if (schema.contains("type")) {
    std::vector<std::string> types;
    if (schema["type"].is_string()) {
      types.push_back(schema["type"]);
    } else {
      for (const auto& t : schema["type"]) types.push_back(t);
    }
    bool ok = false;
    for (const std::string& t : types) ok = ok || JsonHasType(v, t);
    if (!ok) {
      errors->push_back(where + ": " + v.dump().substr(0, 60) + " is not of type " + schema["type"].dump());
      return;
    }
  }
  if (schema.contains("enum")) {
    bool found = false;
    for (const auto& e : schema["enum"]) found = found || e == v;
    if (!found) errors->push_back(where + ": " + v.dump() + " is not one of " + schema["enum"].dump());
  }
  if (v.is_number()) {
    if (schema.contains("minimum") && v.get<double>() < schema["minimum"].get<double>())
      errors->push_back(where + ": " + v.dump() + " < minimum " + schema["minimum"].dump());
    if (schema.contains("maximum") && v.get<double>() > schema["maximum"].get<double>())
      errors->push_back(where + ": " + v.dump() + " > maximum " + schema["maximum"].dump());
  }
  if (v.is_string() && schema.contains("pattern") &&
      !std::regex_search(v.get<std::string>(), std::regex(schema["pattern"].get<std::string>()))) {
    errors->push_back(where + ": " + v.dump() + " does not match " + schema["pattern"].dump());
  }
  if (v.is_object()) {
    const nlohmann::json required = schema.value("required", nlohmann::json::array());
    const nlohmann::json properties = schema.value("properties", nlohmann::json::object());
    for (const auto& r : required) {
      if (!v.contains(r.get<std::string>())) errors->push_back(where + ": missing required '" + r.get<std::string>() + "'");
    }
    for (const auto& [key, sub] : properties.items()) {
      if (v.contains(key)) CheckJsonSchema(sub, v[key], where + "/" + key, errors);
    }
    // additionalProperties as a schema (a map keyed by names, e.g. patches):
    // every member not named in properties must match it.
    if (schema.contains("additionalProperties") && schema["additionalProperties"].is_object()) {
      for (const auto& [key, member] : v.items()) {
        if (!properties.contains(key)) CheckJsonSchema(schema["additionalProperties"], member, where + "/" + key, errors);
      }
    }
  }
  if (v.is_array()) {
    if (schema.contains("minItems") && v.size() < schema["minItems"].get<size_t>())
      errors->push_back(where + ": fewer than " + schema["minItems"].dump() + " items");
    if (schema.contains("maxItems") && v.size() > schema["maxItems"].get<size_t>())
      errors->push_back(where + ": more than " + schema["maxItems"].dump() + " items");
    if (schema.contains("items")) {
      for (size_t i = 0; i < v.size(); ++i) CheckJsonSchema(schema["items"], v[i], where + "/" + std::to_string(i), errors);
    }
  }
}

inline std::vector<std::string> JsonSchemaErrors(const nlohmann::json& schema, const nlohmann::json& v) {
  std::vector<std::string> errors;
  CheckJsonSchema(schema, v, "", &errors);
  return errors;
}

}  // namespace nfp::testing_support
