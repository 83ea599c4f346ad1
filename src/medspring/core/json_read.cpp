#include "medspring/core/json_read.hpp"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "medspring/core/error.hpp"

namespace medspring::json {

nlohmann::json vec(const Vec3& v) {
  return nlohmann::json::array({v.x(), v.y(), v.z()});
}

const nlohmann::json& field(const nlohmann::json& j, const char* key, const std::string& where) {
  if (!j.is_object() || !j.contains(key))
    throw InputError(where, std::string("has no \"") + key + "\"");
  return j.at(key);
}

Vec3 read_vec(const nlohmann::json& j, const std::string& where) {
  if (!j.is_array() || j.size() != 3 || !j[0].is_number() || !j[1].is_number() || !j[2].is_number())
    throw InputError(where, "expected three numbers [x, y, z]");
  const Vec3 v(j[0].get<double>(), j[1].get<double>(), j[2].get<double>());
  if (!v.allFinite()) throw InputError(where, "holds a non-finite number");
  return v;
}

double read_number(const nlohmann::json& j, const std::string& where) {
  if (!j.is_number()) throw InputError(where, "expected a number");
  const double v = j.get<double>();
  if (!std::isfinite(v)) throw InputError(where, "expected a finite number");
  return v;
}

int read_index(const nlohmann::json& j, const std::string& where, int count) {
  if (!j.is_number_integer()) throw InputError(where, "expected a whole number");
  const long v = j.get<long>();
  if (v < 0 || v >= count)
    throw InputError(where, "refers to " + std::to_string(v) + " of " + std::to_string(count));
  return static_cast<int>(v);
}

std::string read_string(const nlohmann::json& j, const char* key, const std::string& where,
                        const std::string& fallback) {
  if (!j.is_object() || !j.contains(key)) return fallback;
  if (!j[key].is_string())
    throw InputError(where + "." + key, "expected a string, not " + j[key].dump());
  return j[key].get<std::string>();
}

nlohmann::json parse(const std::string& text, const std::string& name) {
  try {
    return nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    // Not only parse_error: a number too large for a double ("1e400") is an out_of_range.
    throw InputError(name, std::string("is not valid JSON: ") + e.what());
  }
}

nlohmann::json read_file(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) throw InputError(path, "no such file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, "cannot be opened for reading");
  std::ostringstream text;
  text << in.rdbuf();
  return parse(text.str(), path);
}

void require_format(const nlohmann::json& doc, const std::string& name, const char* format,
                    const char* what, int version) {
  if (!doc.is_object() || read_string(doc, "format", name + ":", "") != format)
    throw InputError(name,
                     std::string("is not ") + what + "; expected \"format\": \"" + format + "\"");
  if (!doc.contains("version") || !doc["version"].is_number_integer() ||
      doc["version"].get<int>() != version)
    throw InputError(
        name + ": version",
        "unsupported (" +
            (doc.contains("version") ? doc["version"].dump() : std::string("missing")) +
            "); this medspring reads version " + std::to_string(version));
}

}  // namespace medspring::json
