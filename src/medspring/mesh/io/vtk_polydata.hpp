#pragma once
/// @file vtk_polydata.hpp
/// @brief VTK XML PolyData (.vtp), the format ParaView opens: points, polylines, triangles and
/// named data arrays. Used for surfaces, skeletons, spokes and simulation frames alike.

#include <iosfwd>
#include <string>
#include <vector>

#include "medspring/core/types.hpp"

namespace medspring {

/// @brief A named array of `components` values per point (or per cell).
struct DataArray {
  std::string name;
  int components = 1;
  std::vector<double> values;  ///< tuples one after another
};

/// @brief The subset of vtkPolyData medspring writes: points, polylines and triangles.
struct PolyData {
  std::vector<Vec3> points;
  std::vector<std::vector<int>> lines;  ///< polylines (two or more point ids each)
  std::vector<Face> triangles;
  std::vector<DataArray> point_data;  ///< one tuple per point
  std::vector<DataArray>
      cell_data;        ///< one tuple per cell: lines first, then triangles (VTK's order)
  std::string comment;  ///< free text put in an XML comment
};

/// @brief Writes PolyData as VTK XML; `binary` uses base64 inline data, else ascii.
void write_polydata(std::ostream& out, const PolyData& data, bool binary = true);

/// @brief Reads the points and triangles (and polylines) of a .vtp written with ascii or
/// uncompressed base64 inline data. `name` appears in error messages.
/// @throws InputError for compressed or appended data, or a malformed file
PolyData read_polydata(std::istream& in, const std::string& name);

}  // namespace medspring
