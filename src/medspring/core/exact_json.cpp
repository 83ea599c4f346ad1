#include "medspring/core/exact_json.hpp"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>

#include "medspring/core/error.hpp"

namespace medspring::exact {

namespace {

constexpr char kAlphabet[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";

std::string base64(const std::vector<unsigned char>& bytes) {
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  for (size_t i = 0; i < bytes.size(); i += 3) {
    const unsigned b0 = bytes[i], b1 = i + 1 < bytes.size() ? bytes[i + 1] : 0,
                   b2 = i + 2 < bytes.size() ? bytes[i + 2] : 0;
    const unsigned w = (b0 << 16) | (b1 << 8) | b2;
    out += kAlphabet[(w >> 18) & 63];
    out += kAlphabet[(w >> 12) & 63];
    out += i + 1 < bytes.size() ? kAlphabet[(w >> 6) & 63] : '=';
    out += i + 2 < bytes.size() ? kAlphabet[w & 63] : '=';
  }
  return out;
}

// false for anything that is not canonical base64.
bool unbase64(const std::string& text, std::vector<unsigned char>& out) {
  if (text.size() % 4 != 0) return false;
  int value[256];
  for (int& v : value) v = -1;
  for (int k = 0; k < 64; ++k) value[static_cast<unsigned char>(kAlphabet[k])] = k;
  out.clear();
  out.reserve(text.size() / 4 * 3);
  for (size_t i = 0; i < text.size(); i += 4) {
    int pad = 0;
    unsigned w = 0;
    for (int k = 0; k < 4; ++k) {
      const unsigned char c = static_cast<unsigned char>(text[i + k]);
      if (c == '=' && i + 4 == text.size() && k >= 2) {
        ++pad;
        w <<= 6;
        continue;
      }
      if (pad > 0 || value[c] < 0) return false;
      w = (w << 6) | static_cast<unsigned>(value[c]);
    }
    out.push_back(static_cast<unsigned char>(w >> 16));
    if (pad < 2) out.push_back(static_cast<unsigned char>(w >> 8));
    if (pad < 1) out.push_back(static_cast<unsigned char>(w));
  }
  return true;
}

}  // namespace

nlohmann::json number(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%a", v);
  return std::string(buf);
}

double read_number(const nlohmann::json& j, const std::string& where) {
  if (!j.is_string())
    throw InputError(where, "expected an exact number (a hex float string such as \"0x1.8p+0\")");
  const std::string s = j.get<std::string>();
  if (s == "nan") return std::nan("");
  if (s == "inf") return HUGE_VAL;
  if (s == "-inf") return -HUGE_VAL;
  const bool hex = s.rfind("0x", 0) == 0 || s.rfind("-0x", 0) == 0;
  char* end = nullptr;
  const double v = hex ? std::strtod(s.c_str(), &end) : 0.0;
  if (!hex || s.empty() || end != s.c_str() + s.size())
    throw InputError(
        where, "\"" + s + "\" is not an exact number (expected a hex float such as \"0x1.8p+0\")");
  return v;
}

nlohmann::json array(const double* values, size_t count) {
  std::vector<unsigned char> bytes(8 * count);
  for (size_t i = 0; i < count; ++i) {
    std::uint64_t u;
    std::memcpy(&u, values + i, 8);
    for (int b = 0; b < 8; ++b) bytes[8 * i + b] = static_cast<unsigned char>(u >> (8 * b));
  }
  return {{"f64le", count}, {"base64", base64(bytes)}};
}

nlohmann::json array(const std::vector<Vec3>& points) {
  std::vector<double> flat;
  flat.reserve(3 * points.size());
  for (const Vec3& p : points) flat.insert(flat.end(), {p.x(), p.y(), p.z()});
  return array(flat.data(), flat.size());
}

std::vector<double> read_array(const nlohmann::json& j, const std::string& where, long count) {
  if (!j.is_object() || !j.contains("f64le") || !j["f64le"].is_number_unsigned() ||
      !j.contains("base64") || !j["base64"].is_string())
    throw InputError(where, "expected {\"f64le\": count, \"base64\": \"...\"}");
  const size_t n = j["f64le"].get<size_t>();
  if (count >= 0 && n != static_cast<size_t>(count))
    throw InputError(where,
                     "holds " + std::to_string(n) + " numbers; expected " + std::to_string(count));
  std::vector<unsigned char> bytes;
  if (!unbase64(j["base64"].get<std::string>(), bytes))
    throw InputError(where, "is not valid base64");
  if (bytes.size() != 8 * n)
    throw InputError(where, "holds " + std::to_string(bytes.size()) + " bytes; expected " +
                                std::to_string(8 * n) + " (truncated?)");
  std::vector<double> out(n);
  for (size_t i = 0; i < n; ++i) {
    std::uint64_t u = 0;
    for (int b = 0; b < 8; ++b) u |= static_cast<std::uint64_t>(bytes[8 * i + b]) << (8 * b);
    std::memcpy(&out[i], &u, 8);
  }
  return out;
}

Eigen::VectorXd read_vector(const nlohmann::json& j, const std::string& where, long count) {
  const std::vector<double> a = read_array(j, where, count);
  return Eigen::Map<const Eigen::VectorXd>(a.data(), static_cast<Eigen::Index>(a.size()));
}

std::vector<Vec3> read_points(const nlohmann::json& j, const std::string& where) {
  const std::vector<double> a = read_array(j, where);
  if (a.size() % 3 != 0) throw InputError(where, "expected three numbers per point");
  std::vector<Vec3> out;
  for (size_t i = 0; i < a.size(); i += 3) out.emplace_back(a[i], a[i + 1], a[i + 2]);
  return out;
}

nlohmann::json vec(const Vec3& v) {
  return nlohmann::json::array({number(v.x()), number(v.y()), number(v.z())});
}

Vec3 read_vec(const nlohmann::json& j, const std::string& where) {
  if (!j.is_array() || j.size() != 3)
    throw InputError(where, "expected [x, y, z] as exact numbers");
  return {read_number(j[0], where + "[0]"), read_number(j[1], where + "[1]"),
          read_number(j[2], where + "[2]")};
}

std::uint64_t fnv1a(const void* data, size_t size, std::uint64_t h) {
  const auto* p = static_cast<const unsigned char*>(data);
  for (size_t i = 0; i < size; ++i) {
    h ^= p[i];
    h *= 1099511628211ull;
  }
  return h;
}

std::string hash_text(std::uint64_t h) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "fnv1a64:%016llx", static_cast<unsigned long long>(h));
  return buf;
}

std::string file_hash(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path.string(), "cannot be read (to hash it)");
  std::uint64_t h = 14695981039346656037ull;
  std::vector<char> buf(1 << 16);
  while (in) {
    in.read(buf.data(), static_cast<std::streamsize>(buf.size()));
    h = fnv1a(buf.data(), static_cast<size_t>(in.gcount()), h);
  }
  if (in.bad()) throw InputError(path.string(), "cannot be read (to hash it)");
  return hash_text(h);
}

}  // namespace medspring::exact
