#pragma once
/// @file fem_model.hpp
/// @brief Linear-tetrahedron finite elements of a hyperelastic solid, as a StaticEnergy.
///
/// Per tet, F = Ds Dm^-1 (Ds, Dm: edge vectors from node 0, deformed and at rest), energy
/// V psi(F), forces V P b_n, and stiffness V G^T (dP/dF) G with G = dvec(F)/dx (constant).
/// The tets are evaluated in parallel (OpenMP), a colour at a time: no two tets of one colour
/// share a node, so each writes its own entries, and every entry sums its tets in colour order
/// whatever the thread count. The tangent keeps one sparsity pattern, which lets the solver
/// analyse it once.

#include "medspring/fem/elasticity.hpp"
#include "medspring/fem/statics.hpp"
#include "medspring/fem/tet_mesh.hpp"

namespace medspring {

class FemModel final : public StaticEnergy {
 public:
  /// @throws InputError(name, ...) for a mesh that fails validate_tet_mesh
  FemModel(const TetMesh& mesh, Material material, const Lame& lame, const std::string& name);
  int num_points() const override { return m_mesh.num_nodes(); }
  double energy(const Eigen::VectorXd& x) const override;
  void gradient(const Eigen::VectorXd& x, Eigen::VectorXd& g) const override;
  Eigen::SparseMatrix<double> hessian(const Eigen::VectorXd& x, bool project) const override;

  /// @brief Threads for the element loops (results do not depend on it); default 1.
  void set_threads(int threads) { m_threads = threads < 1 ? 1 : threads; }
  const TetMesh& mesh() const { return m_mesh; }
  /// @brief Rest positions, stacked (3n).
  Eigen::VectorXd rest_positions() const;
  /// @brief Total volume at x (signed tets summed).
  double volume(const Eigen::VectorXd& x) const;
  /// @brief Smallest det F over the tets at x (<= 0: some tet inverted).
  double min_jacobian(const Eigen::VectorXd& x) const;

 private:
  Mat3 deformation(const Eigen::VectorXd& x, int t) const;
  template <class Body>
  void for_each_tet_by_colour(const Body& body) const;
  TetMesh m_mesh;
  Eigen::SparseMatrix<double> m_pattern;  // the tangent's nonzeros: 3x3 blocks of node pairs
  std::vector<std::array<int, 16>>
      m_slot;  // per tet and corner pair (n, m): where block (n, m)'s first column starts
  std::vector<int> m_by_colour;  // the tets, grouped by colour
  std::vector<int>
      m_colour_start;  // colour c: m_by_colour[m_colour_start[c] .. m_colour_start[c + 1])

  Material m_material;
  Lame m_lame;
  std::vector<Mat3> m_dm_inv;
  std::vector<double> m_volume;
  int m_threads = 1;
};

}  // namespace medspring
