#include <cstring>
#include <istream>
#include <iterator>
#include <ostream>
#include <sstream>

#include "medspring/core/error.hpp"
#include "medspring/mesh/io/mesh_io.hpp"
#include "medspring/mesh/io/vtk_polydata.hpp"

namespace medspring {

namespace {

const char* kBase64 = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";

std::string base64_encode(const std::string& bytes) {
  std::string out;
  out.reserve((bytes.size() + 2) / 3 * 4);
  size_t i = 0;
  for (; i + 2 < bytes.size(); i += 3) {
    const unsigned v = (static_cast<unsigned char>(bytes[i]) << 16) |
                       (static_cast<unsigned char>(bytes[i + 1]) << 8) |
                       static_cast<unsigned char>(bytes[i + 2]);
    out += kBase64[(v >> 18) & 63];
    out += kBase64[(v >> 12) & 63];
    out += kBase64[(v >> 6) & 63];
    out += kBase64[v & 63];
  }
  if (i < bytes.size()) {
    unsigned v = static_cast<unsigned char>(bytes[i]) << 16;
    if (i + 1 < bytes.size()) v |= static_cast<unsigned char>(bytes[i + 1]) << 8;
    out += kBase64[(v >> 18) & 63];
    out += kBase64[(v >> 12) & 63];
    out += i + 1 < bytes.size() ? kBase64[(v >> 6) & 63] : '=';
    out += '=';
  }
  return out;
}

std::string base64_decode(const std::string& text, const std::string& name) {
  std::string out;
  unsigned v = 0;
  int bits = 0;
  for (char c : text) {
    if (c == '=' || std::isspace(static_cast<unsigned char>(c))) continue;
    const char* p = std::strchr(kBase64, c);
    if (!p || c == '\0') throw InputError(name, "binary data array is not valid base64");
    v = (v << 6) | static_cast<unsigned>(p - kBase64);
    bits += 6;
    if (bits >= 8) {
      bits -= 8;
      out += static_cast<char>((v >> bits) & 0xFF);
    }
  }
  return out;
}

template <class T>
std::string encode_block(const std::vector<T>& values) {
  // VTK's inline binary: a UInt32 byte count, then the raw little-endian values, base64 encoded.
  const std::uint32_t n = static_cast<std::uint32_t>(values.size() * sizeof(T));
  std::string raw(reinterpret_cast<const char*>(&n), 4);
  raw.append(reinterpret_cast<const char*>(values.data()), n);
  return base64_encode(raw);
}

template <class T>
void write_array(std::ostream& out, const char* type, const std::string& name, int components,
                 const std::vector<T>& values, bool binary) {
  out << "        <DataArray type=\"" << type << "\"";
  if (!name.empty()) out << " Name=\"" << name << "\"";
  if (components > 1) out << " NumberOfComponents=\"" << components << "\"";
  out << " format=\"" << (binary ? "binary" : "ascii") << "\">\n          ";
  if (binary) {
    out << encode_block(values);
  } else {
    for (size_t i = 0; i < values.size(); ++i)
      out << values[i] << (i + 1 < values.size() ? " " : "");
  }
  out << "\n        </DataArray>\n";
}

void write_cells(std::ostream& out, const char* tag, const std::vector<std::vector<int>>& cells,
                 bool binary) {
  std::vector<std::int32_t> conn, offsets;
  for (const auto& c : cells) {
    conn.insert(conn.end(), c.begin(), c.end());
    offsets.push_back(static_cast<std::int32_t>(conn.size()));
  }
  out << "      <" << tag << ">\n";
  write_array(out, "Int32", "connectivity", 1, conn, binary);
  write_array(out, "Int32", "offsets", 1, offsets, binary);
  out << "      </" << tag << ">\n";
}

// --- reading: a small scanner over the XML text, enough for PolyData files.

std::string attribute(const std::string& tag, const std::string& key) {
  const std::string pat = " " + key + "=\"";
  const auto p = tag.find(pat);
  if (p == std::string::npos) return {};
  const auto s = p + pat.size();
  const auto e = tag.find('"', s);
  return e == std::string::npos ? std::string() : tag.substr(s, e - s);
}

struct RawArray {
  std::string type, name, format, text;
  int components = 1;
};

// Finds the DataArrays inside the first <section> ... </section>.
std::vector<RawArray> arrays_in(const std::string& xml, const std::string& section,
                                const std::string& name) {
  std::vector<RawArray> out;
  const auto open = xml.find("<" + section);
  if (open == std::string::npos) return out;
  const auto close = xml.find("</" + section + ">", open);
  if (close == std::string::npos)
    throw InputError(name, "<" + section + "> is not closed (truncated?)");
  size_t pos = open;
  while (true) {
    const auto a = xml.find("<DataArray", pos);
    if (a == std::string::npos || a > close) break;
    const auto tag_end = xml.find('>', a);
    if (tag_end == std::string::npos || tag_end > close)
      throw InputError(name, "malformed DataArray tag");
    const std::string tag = xml.substr(a, tag_end - a + 1);
    RawArray r;
    r.type = attribute(tag, "type");
    r.name = attribute(tag, "Name");
    r.format = attribute(tag, "format");
    const std::string nc = attribute(tag, "NumberOfComponents");
    r.components = nc.empty() ? 1 : std::atoi(nc.c_str());
    const auto end = xml.find("</DataArray>", tag_end);
    if (end == std::string::npos || end > close)
      throw InputError(name, "DataArray is not closed (truncated?)");
    r.text = xml.substr(tag_end + 1, end - tag_end - 1);
    out.push_back(r);
    pos = end;
  }
  return out;
}

std::vector<double> decode(const RawArray& a, const std::string& name,
                           const std::string& header_type) {
  std::vector<double> v;
  if (a.format == "ascii") {
    std::istringstream in(a.text);
    double x;
    while (in >> x) v.push_back(x);
    if (!in.eof()) throw InputError(name, "DataArray '" + a.name + "' holds a non-number");
    return v;
  }
  if (a.format != "binary")
    throw InputError(name, "DataArray format '" + a.format +
                               "' is not supported; expected ascii or binary (inline)");
  const std::string raw = base64_decode(a.text, name);
  const size_t hsize = header_type == "UInt64" ? 8 : 4;
  if (raw.size() < hsize) throw InputError(name, "binary DataArray '" + a.name + "' is truncated");
  std::uint64_t nbytes = 0;
  std::memcpy(&nbytes, raw.data(), hsize);
  if (nbytes > raw.size() - hsize)
    throw InputError(name, "binary DataArray '" + a.name + "' is truncated");
  const char* p = raw.data() + hsize;
  auto read_all = [&](auto tag) {
    using T = decltype(tag);
    const size_t n = nbytes / sizeof(T);
    for (size_t i = 0; i < n; ++i) {
      T x;
      std::memcpy(&x, p + i * sizeof(T), sizeof(T));
      v.push_back(static_cast<double>(x));
    }
  };
  if (a.type == "Float32")
    read_all(float{});
  else if (a.type == "Float64")
    read_all(double{});
  else if (a.type == "Int32")
    read_all(std::int32_t{});
  else if (a.type == "Int64")
    read_all(std::int64_t{});
  else if (a.type == "UInt32")
    read_all(std::uint32_t{});
  else if (a.type == "UInt64")
    read_all(std::uint64_t{});
  else if (a.type == "UInt8")
    read_all(std::uint8_t{});
  else
    throw InputError(name, "DataArray type '" + a.type + "' is not supported");
  return v;
}

std::vector<std::vector<int>> read_cells(const std::string& xml, const std::string& section,
                                         const std::string& name, const std::string& header_type,
                                         size_t num_points) {
  std::vector<std::vector<int>> cells;
  const auto arrays = arrays_in(xml, section, name);
  if (arrays.empty()) return cells;
  std::vector<double> conn, offsets;
  for (const auto& a : arrays) {
    if (a.name == "connectivity") conn = decode(a, name, header_type);
    if (a.name == "offsets") offsets = decode(a, name, header_type);
  }
  size_t start = 0;
  for (double o : offsets) {
    if (!(o >= static_cast<double>(start) && o <= static_cast<double>(conn.size())))
      throw InputError(name, "<" + section + "> offsets are out of order or past the connectivity");
    const size_t end = static_cast<size_t>(o);
    std::vector<int> c;
    for (size_t i = start; i < end; ++i) {
      if (!(conn[i] >= 0 && conn[i] < static_cast<double>(num_points)))
        throw InputError(name, "<" + section + "> refers to a point that does not exist");
      c.push_back(static_cast<int>(conn[i]));
    }
    cells.push_back(std::move(c));
    start = end;
  }
  return cells;
}

}  // namespace

void write_polydata(std::ostream& out, const PolyData& data, bool binary) {
  out.precision(9);
  out << "<?xml version=\"1.0\"?>\n";
  out << "<!-- medspring SPACE=LPS units=mm" << (data.comment.empty() ? "" : " " + data.comment)
      << " -->\n";
  out << "<VTKFile type=\"PolyData\" version=\"1.0\" byte_order=\"LittleEndian\" "
         "header_type=\"UInt32\">\n";
  out << "  <PolyData>\n";
  out << "    <Piece NumberOfPoints=\"" << data.points.size()
      << "\" NumberOfVerts=\"0\" NumberOfLines=\"" << data.lines.size()
      << "\" NumberOfStrips=\"0\" NumberOfPolys=\"" << data.triangles.size() << "\">\n";
  auto write_data = [&](const char* tag, const std::vector<DataArray>& arrays) {
    if (arrays.empty()) return;
    out << "      <" << tag << ">\n";
    for (const auto& a : arrays) {
      std::vector<float> f(a.values.begin(), a.values.end());
      write_array(out, "Float32", a.name, a.components, f, binary);
    }
    out << "      </" << tag << ">\n";
  };
  write_data("PointData", data.point_data);
  write_data("CellData", data.cell_data);
  out << "      <Points>\n";
  std::vector<double> xyz;
  xyz.reserve(data.points.size() * 3);
  for (const Vec3& p : data.points) xyz.insert(xyz.end(), {p.x(), p.y(), p.z()});
  write_array(out, "Float64", "Points", 3, xyz, binary);
  out << "      </Points>\n";
  if (!data.lines.empty()) write_cells(out, "Lines", data.lines, binary);
  if (!data.triangles.empty()) {
    std::vector<std::vector<int>> polys;
    polys.reserve(data.triangles.size());
    for (const Face& f : data.triangles) polys.push_back({f[0], f[1], f[2]});
    write_cells(out, "Polys", polys, binary);
  }
  out << "    </Piece>\n  </PolyData>\n</VTKFile>\n";
}

PolyData read_polydata(std::istream& in, const std::string& name) {
  const std::string xml((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const auto vtk = xml.find("<VTKFile");
  if (vtk == std::string::npos)
    throw InputError(name, "has no <VTKFile> element; expected VTK XML PolyData");
  const std::string vtk_tag = xml.substr(vtk, xml.find('>', vtk) - vtk);
  if (attribute(vtk_tag, "type") != "PolyData")
    throw InputError(name, "is a VTK file but not PolyData");
  if (!attribute(vtk_tag, "compressor").empty())
    throw InputError(name,
                     "uses compressed data; save it uncompressed (ParaView: Data Mode ascii or "
                     "binary, no compression)");
  if (xml.find("<AppendedData") != std::string::npos)
    throw InputError(name, "uses appended data; save it with inline ascii or binary data");
  if (attribute(vtk_tag, "byte_order") == "BigEndian")
    throw InputError(name, "big-endian VTK data is not supported");
  const std::string header_type = attribute(vtk_tag, "header_type");
  PolyData data;
  const auto pts = arrays_in(xml, "Points", name);
  if (pts.empty()) throw InputError(name, "has no <Points>");
  const std::vector<double> xyz = decode(pts[0], name, header_type);
  if (xyz.size() % 3 != 0) throw InputError(name, "point coordinates are not a multiple of 3");
  for (size_t i = 0; i < xyz.size(); i += 3)
    data.points.emplace_back(xyz[i], xyz[i + 1], xyz[i + 2]);
  for (const auto& c : read_cells(xml, "Polys", name, header_type, data.points.size())) {
    if (c.size() < 3) throw InputError(name, "a polygon has fewer than 3 points");
    for (size_t k = 1; k + 1 < c.size(); ++k) data.triangles.push_back({c[0], c[k], c[k + 1]});
  }
  data.lines = read_cells(xml, "Lines", name, header_type, data.points.size());
  const auto comment_end = xml.find("-->");
  if (comment_end != std::string::npos && comment_end < vtk)
    data.comment = xml.substr(0, comment_end);
  return data;
}

TriMesh read_vtp(std::istream& in, const std::string& name, MeshReadInfo& info) {
  PolyData data = read_polydata(in, name);
  note_space(data.comment, info);
  TriMesh mesh;
  mesh.vertices = std::move(data.points);
  mesh.faces = std::move(data.triangles);
  return mesh;
}

void write_vtp(std::ostream& out, const TriMesh& mesh, const MeshWriteOptions& options) {
  PolyData data;
  data.points = mesh.vertices;
  data.triangles = mesh.faces;
  data.comment = options.comment;
  write_polydata(out, data, options.binary);
}

}  // namespace medspring
