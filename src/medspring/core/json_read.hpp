#pragma once
/// @file json_read.hpp
/// @brief Reading JSON documents (medial.json, model.json, scenarios) with messages that name
/// the field at fault, e.g. "model.json: families.spoke.springs.points[12]: refers to 900 of 800".

#include <nlohmann/json.hpp>
#include <string>

#include "medspring/core/types.hpp"

namespace medspring::json {

/// @brief [x, y, z].
nlohmann::json vec(const Vec3& v);
/// @brief j[key], which must exist. @throws InputError(where, ...) otherwise
const nlohmann::json& field(const nlohmann::json& j, const char* key, const std::string& where);
/// @brief Three finite numbers. @throws InputError(where, ...) otherwise
Vec3 read_vec(const nlohmann::json& j, const std::string& where);
/// @brief A finite number. @throws InputError(where, ...) otherwise
double read_number(const nlohmann::json& j, const std::string& where);
/// @brief A whole number in [0, count). @throws InputError(where, ...) otherwise
int read_index(const nlohmann::json& j, const std::string& where, int count);
/// @brief j[key] as a string, or `fallback` when absent. @throws InputError(where.key, ...) when
/// not a string
std::string read_string(const nlohmann::json& j, const char* key, const std::string& where,
                        const std::string& fallback);
/// @brief Parses `text` as JSON. @throws InputError(name, "is not valid JSON: ...") otherwise
/// @brief Checks that `doc` is an object with "format": `format` and "version": `version`.
/// @throws InputError naming `name`: "is not <what>" or the unsupported version
void require_format(const nlohmann::json& doc, const std::string& name, const char* format,
                    const char* what, int version = 1);

nlohmann::json parse(const std::string& text, const std::string& name);
/// @brief Reads and parses a JSON file. @throws InputError naming the file when it is missing or
/// malformed
nlohmann::json read_file(const std::string& path);

}  // namespace medspring::json
