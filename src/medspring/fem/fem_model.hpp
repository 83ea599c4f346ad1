#pragma once
/// @file fem_model.hpp
/// @brief Tetrahedral finite elements of a hyperelastic solid, linear (4-node) or quadratic
/// (10-node, straight edges), as a StaticEnergy.
///
/// At each quadrature point q of a tet, F = sum_a x_a (grad N_a)^T with the rest-state shape
/// gradients grad N_a = Dm^-T dN_a/dxi (Dm: the rest edge vectors from corner 0; constant over
/// a straight-edged tet); energy sum_q w_q psi(F_q), forces w_q P_q grad N_a, stiffness
/// w_q G_q^T (dP/dF) G_q with G_q = dvec(F_q)/dx. Linear tets take one point (F is constant);
/// quadratic ones the 4-point rule of degree 2 (Keast 1986; CalculiX's C3D10), w_q = V / 4.
/// The tets are evaluated in parallel (OpenMP), a colour at a time: no two tets of one colour
/// share a node, so each writes its own entries, and every entry sums its tets in colour order
/// whatever the thread count. The tangent keeps one sparsity pattern, which lets the solver
/// analyse it once.

#include "medspring/fem/elasticity.hpp"
#include "medspring/fem/quadratic_mesh.hpp"
#include "medspring/fem/statics.hpp"
#include "medspring/fem/tet_mesh.hpp"

namespace medspring {

class FemModel final : public StaticEnergy {
 public:
  /// @brief Linear tets on `mesh`.
  /// @throws InputError(name, ...) for a mesh that fails validate_tet_mesh
  FemModel(const TetMesh& mesh, Material material, const Lame& lame, const std::string& name);
  /// @brief Quadratic tets on `mesh` (its corners' mesh is checked as above).
  FemModel(const QuadraticTetMesh& mesh, Material material, const Lame& lame,
           const std::string& name);
  int num_points() const override { return static_cast<int>(m_nodes.size()); }
  double energy(const Eigen::VectorXd& x) const override;
  void gradient(const Eigen::VectorXd& x, Eigen::VectorXd& g) const override;
  Eigen::SparseMatrix<double> hessian(const Eigen::VectorXd& x, bool project) const override;

  /// @brief Threads for the element loops (results do not depend on it); default 1.
  void set_threads(int threads) { m_threads = threads < 1 ? 1 : threads; }
  /// @brief The corners' (linear) mesh; its nodes are the first nodes of this model.
  const TetMesh& mesh() const { return m_mesh; }
  /// @brief Nodes per tet: 4 (linear) or 10 (quadratic).
  int nodes_per_tet() const { return m_per_tet; }
  /// @brief Rest positions, stacked (3n).
  Eigen::VectorXd rest_positions() const;
  /// @brief Total volume at x: det F integrated over the tets (exact for both orders).
  double volume(const Eigen::VectorXd& x) const;
  /// @brief Smallest det F over the tets' quadrature points at x (<= 0: some tet inverted).
  double min_jacobian(const Eigen::VectorXd& x) const;

 private:
  void build(const std::string& name);
  const int* tet_nodes(int t) const { return m_tet_nodes.data() + m_per_tet * t; }
  Mat3 deformation(const Eigen::VectorXd& x, int t, int q) const;
  // Shape gradients of tet t at its quadrature point q (m_per_tet of them).
  void shape_gradients(int t, int q, Vec3* grad) const;
  template <class Body>
  void for_each_tet_by_colour(const Body& body) const;
  void add_tet_hessian(const Eigen::VectorXd& x, int t, bool project, double* values,
                       const int* outer) const;

  TetMesh m_mesh;
  std::vector<Vec3> m_nodes;     // all nodes: the corners, then (quadratic) the edges' midpoints
  int m_per_tet = 4;             // nodes per tet
  std::vector<int> m_tet_nodes;  // m_per_tet per tet
  Eigen::SparseMatrix<double> m_pattern;  // the tangent's nonzeros: 3x3 blocks of node pairs
  std::vector<int> m_slot;       // per tet and node pair (n, m): where block (n, m)'s first column
                                 // starts; m_per_tet^2 per tet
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
