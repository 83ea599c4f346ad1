#pragma once
/// @file fem_model.hpp
/// @brief Linear-tetrahedron finite elements of a hyperelastic solid, as a StaticEnergy.
///
/// Per tet, F = Ds Dm^-1 (Ds, Dm: edge vectors from node 0, deformed and at rest), energy
/// V psi(F), forces V P b_n, and stiffness V G^T (dP/dF) G with G = dvec(F)/dx (constant).

#include "fem/elasticity.hpp"
#include "fem/statics.hpp"
#include "fem/tet_mesh.hpp"

namespace medspring {

class FemModel final : public StaticEnergy {
 public:
  /// @throws InputError(name, ...) for a mesh that fails validate_tet_mesh
  FemModel(const TetMesh& mesh, Material material, const Lame& lame, const std::string& name);
  int num_points() const override { return m_mesh.num_nodes(); }
  double energy(const Eigen::VectorXd& x) const override;
  void gradient(const Eigen::VectorXd& x, Eigen::VectorXd& g) const override;
  Eigen::SparseMatrix<double> hessian(const Eigen::VectorXd& x, bool project) const override;

  const TetMesh& mesh() const { return m_mesh; }
  /// @brief Rest positions, stacked (3n).
  Eigen::VectorXd rest_positions() const;
  /// @brief Total volume at x (signed tets summed).
  double volume(const Eigen::VectorXd& x) const;
  /// @brief Smallest det F over the tets at x (<= 0: some tet inverted).
  double min_jacobian(const Eigen::VectorXd& x) const;

 private:
  Mat3 deformation(const Eigen::VectorXd& x, int t) const;
  TetMesh m_mesh;
  Material m_material;
  Lame m_lame;
  std::vector<Mat3> m_dm_inv;
  std::vector<double> m_volume;
};

}  // namespace medspring
