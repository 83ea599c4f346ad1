#pragma once
/// @file exact_json.hpp
/// @brief Numbers in JSON that read back bit for bit (for checkpoints): a double as a C99 hex
/// float string ("0x1.999999999999ap-4"; also "inf", "-inf", "nan"), an array of doubles as
/// the base64 of its raw little-endian bytes, and FNV-1a 64-bit hashes for identities and
/// checksums.

#include <Eigen/Core>
#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "medspring/core/types.hpp"

namespace medspring::exact {

/// @brief `v` as a hex float string.
nlohmann::json number(double v);
/// @brief A hex float string back as the very same double. @throws InputError(where, ...) otherwise
double read_number(const nlohmann::json& j, const std::string& where);

/// @brief {"f64le": count, "base64": "..."}: the doubles' raw little-endian bytes.
nlohmann::json array(const double* values, size_t count);
inline nlohmann::json array(const Eigen::VectorXd& v) {
  return array(v.data(), static_cast<size_t>(v.size()));
}
nlohmann::json array(const std::vector<Vec3>& points);
/// @brief An array() back; `count` >= 0 requires that many values.
/// @throws InputError(where, ...) for another shape, bad base64 or another count
std::vector<double> read_array(const nlohmann::json& j, const std::string& where, long count = -1);
Eigen::VectorXd read_vector(const nlohmann::json& j, const std::string& where, long count = -1);
std::vector<Vec3> read_points(const nlohmann::json& j, const std::string& where);

/// @brief [x, y, z] as hex floats, and back.
nlohmann::json vec(const Vec3& v);
Vec3 read_vec(const nlohmann::json& j, const std::string& where);

/// @brief FNV-1a (64 bits) of bytes, chained from `seed`.
std::uint64_t fnv1a(const void* data, size_t size, std::uint64_t seed = 14695981039346656037ull);
/// @brief "fnv1a64:" and 16 hex digits.
std::string hash_text(std::uint64_t h);
/// @brief hash_text() of a file's contents. @throws InputError naming the file when it cannot be
/// read
std::string file_hash(const std::filesystem::path& path);

}  // namespace medspring::exact
