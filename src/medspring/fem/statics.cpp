#include "medspring/fem/statics.hpp"

#include <dlfcn.h>
#include <omp.h>

#include <Eigen/CholmodSupport>
#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <set>

#include "medspring/core/error.hpp"
#include "medspring/core/log.hpp"
#include "medspring/fem/self_contact.hpp"
#include "medspring/model/spring_forces.hpp"

namespace medspring {

double SpringEnergy::energy(const Eigen::VectorXd& x) const {
  return elastic_energy(m_model, x);
}

void SpringEnergy::gradient(const Eigen::VectorXd& x, Eigen::VectorXd& g) const {
  g.setZero(x.size());
  add_elastic_forces(m_model, x, g);
  g = -g;
}

Eigen::SparseMatrix<double> SpringEnergy::hessian(const Eigen::VectorXd& x, bool project) const {
  return stiffness_matrix(m_model, x, project, false);
}

Eigen::SparseMatrix<double> SpringEnergy::low_rank(const Eigen::VectorXd& x, bool project,
                                                   Eigen::VectorXd& coef) const {
  Eigen::VectorXd u, cluster_coef;
  const double volume = volume_rank_one(m_model, x, u);
  const Eigen::SparseMatrix<double> clusters = project ? Eigen::SparseMatrix<double>(x.size(), 0)
                                                       : cluster_coupling(m_model, x, cluster_coef);
  const int first = volume > 0 ? 1 : 0;
  coef.resize(first + clusters.cols());
  std::vector<Eigen::Triplet<double>> t;
  if (volume > 0) {
    coef[0] = volume;
    for (int i = 0; i < u.size(); ++i)
      if (u[i] != 0) t.emplace_back(i, 0, u[i]);
  }
  for (int k = 0; k < clusters.outerSize(); ++k) {
    coef[first + k] = cluster_coef[k];
    for (Eigen::SparseMatrix<double>::InnerIterator it(clusters, k); it; ++it)
      t.emplace_back(it.row(), first + k, it.value());
  }
  Eigen::SparseMatrix<double> q(x.size(), coef.size());
  q.setFromTriplets(t.begin(), t.end());
  return q;
}

double AnchoredEnergy::energy(const Eigen::VectorXd& x) const {
  double e = m_inner.energy(x);
  for (size_t k = 0; k < m_points.size(); ++k)
    e += 0.5 * m_k[k] * (x.segment<3>(3 * m_points[k]) - m_anchors[k]).squaredNorm();
  return e;
}

void AnchoredEnergy::gradient(const Eigen::VectorXd& x, Eigen::VectorXd& g) const {
  m_inner.gradient(x, g);
  for (size_t k = 0; k < m_points.size(); ++k)
    g.segment<3>(3 * m_points[k]) += m_k[k] * (x.segment<3>(3 * m_points[k]) - m_anchors[k]);
}

Eigen::SparseMatrix<double> AnchoredEnergy::hessian(const Eigen::VectorXd& x, bool project) const {
  Eigen::SparseMatrix<double> h = m_inner.hessian(x, project);
  for (size_t k = 0; k < m_points.size(); ++k)
    for (int a = 0; a < 3; ++a) h.coeffRef(3 * m_points[k] + a, 3 * m_points[k] + a) += m_k[k];
  return h;
}

namespace {

// A point of the surface the spheres act on: a point, or a blend of a face's corners.
struct ContactSample {
  std::array<int, 3> point{};
  std::array<double, 3> weight{};
  int count = 0;
};

// The points, and on the faces a grid of samples a quarter of their edges apart (edges once),
// so a sphere smaller than a face cannot slip between the points.
std::vector<ContactSample> contact_samples(const StaticLoads& loads) {
  std::vector<ContactSample> out;
  for (int i : loads.contact_points) out.push_back({{i, 0, 0}, {1, 0, 0}, 1});
  constexpr int kSplit = 4;
  std::set<std::pair<int, int>> edges;
  for (const Face& f : loads.contact_faces) {
    for (int e = 0; e < 3; ++e) {
      const int a = f[e], b = f[(e + 1) % 3];
      if (!edges.insert(std::minmax(a, b)).second) continue;
      for (int k = 1; k < kSplit; ++k)
        out.push_back({{a, b, 0}, {1.0 - double(k) / kSplit, double(k) / kSplit, 0}, 2});
    }
    for (int i = 1; i < kSplit; ++i)
      for (int j = 1; i + j < kSplit; ++j)
        out.push_back({{f[0], f[1], f[2]},
                       {double(i) / kSplit, double(j) / kSplit, double(kSplit - i - j) / kSplit},
                       3});
  }
  return out;
}

// Everything of one solve that does not change between Newton iterations.
struct Problem {
  const StaticEnergy& energy;
  const StaticLoads& loads;
  int n = 0;
  std::vector<int> free_index;  // per coordinate: its index among the free ones, or -1
  int free_count = 0;
  double kc = 0;  // contact stiffness
  std::vector<ContactSample> samples;
  std::unique_ptr<SelfContact> self;  // where the loads ask for it
};

// The penalty on a point `pen` deep inside a sphere: quadratic, k_c pen^2 / 2 less a shift,
// but cubic over the first `width` of depth, so its stiffness rises smoothly from zero and
// Newton does not cycle as points touch and leave (C2 at the surface).
struct Penalty {
  double energy, force, stiffness;  // phi, phi', phi''
};
Penalty smoothed_penalty(double kc, double width, double pen) {
  if (pen <= 0) return {0, 0, 0};
  if (pen < width)
    return {kc * pen * pen * pen / (6 * width), kc * pen * pen / (2 * width), kc * pen / width};
  return {kc * (pen * pen / 2 - width * pen / 2 + width * width / 6), kc * (pen - width / 2), kc};
}

// The cubic start's width, of the sphere's radius: wide enough that Newton sees a smooth
// stiffness, narrow enough that the contact is felt at once.
constexpr double kPenaltySmoothing = 0.02;

Vec3 sample_position(const ContactSample& c, const Eigen::VectorXd& x) {
  Vec3 y = Vec3::Zero();
  for (int k = 0; k < c.count; ++k) y += c.weight[k] * x.segment<3>(3 * c.point[k]);
  return y;
}

double contact_energy(const Problem& p, const Eigen::VectorXd& x,
                      const std::vector<StaticSphere>& spheres) {
  double e = 0;
  for (const StaticSphere& s : spheres)
    for (const ContactSample& c : p.samples)
      e += smoothed_penalty(p.kc, kPenaltySmoothing * s.radius,
                            s.radius - (sample_position(c, x) - s.center).norm())
               .energy;
  return e;
}

// Adds the contact gradient to g and (when h is given) its Hessian blocks: in `h` the normal
// part phi'' n n^T (positive semidefinite), in `transverse` the rest of the exact Hessian,
// -phi'/d (I - n n^T) (negative: left out of a projected tangent). Returns the force of the
// body on the spheres.
Vec3 add_contact(const Problem& p, const Eigen::VectorXd& x,
                 const std::vector<StaticSphere>& spheres, Eigen::VectorXd& g,
                 std::vector<Eigen::Triplet<double>>* h,
                 std::vector<Eigen::Triplet<double>>* transverse, double* deepest) {
  Vec3 on_spheres = Vec3::Zero();
  for (const StaticSphere& s : spheres)
    for (const ContactSample& c : p.samples) {
      const Vec3 y = sample_position(c, x) - s.center;
      const double d = y.norm(), pen = s.radius - d;
      if (pen <= 0) continue;
      const Vec3 normal = d > 0 ? Vec3(y / d) : Vec3::UnitZ();
      const Penalty pe = smoothed_penalty(p.kc, kPenaltySmoothing * s.radius, pen);
      for (int k = 0; k < c.count; ++k)
        g.segment<3>(3 * c.point[k]) -= c.weight[k] * pe.force * normal;
      on_spheres -= pe.force * normal;
      if (deepest) *deepest = std::max(*deepest, pen);
      if (!h) continue;
      const Mat3 nn = normal * normal.transpose();
      const Mat3 side = d > 0 ? Mat3(-pe.force / d * (Mat3::Identity() - nn)) : Mat3(Mat3::Zero());
      for (int k = 0; k < c.count; ++k)
        for (int l = 0; l < c.count; ++l) {
          const double w = c.weight[k] * c.weight[l];
          for (int a = 0; a < 3; ++a)
            for (int b = 0; b < 3; ++b) {
              h->emplace_back(3 * c.point[k] + a, 3 * c.point[l] + b, w * pe.stiffness * nn(a, b));
              if (transverse)
                transverse->emplace_back(3 * c.point[k] + a, 3 * c.point[l] + b, w * side(a, b));
            }
        }
    }
  return on_spheres;
}

double total_energy(const Problem& p, const Eigen::VectorXd& x, const Eigen::VectorXd& force,
                    const std::vector<StaticSphere>& spheres) {
  double e = p.energy.energy(x);
  if (!std::isfinite(e)) return std::numeric_limits<double>::infinity();
  if (force.size()) e -= force.dot(x);
  if (p.self) e += p.self->energy(x);
  return e + contact_energy(p, x, spheres);
}

// The lower triangle of the free rows and columns (what CHOLMOD reads). The free coordinates
// keep their order, so each column's rows come out sorted: no triplets, no sort.
Eigen::SparseMatrix<double> free_block(const Problem& p, const Eigen::SparseMatrix<double>& h) {
  Eigen::SparseMatrix<double> a(p.free_count, p.free_count);
  a.reserve(h.nonZeros() / 2 + p.free_count);
  for (int c = 0; c < h.outerSize(); ++c) {
    const int fc = p.free_index[c];
    if (fc < 0) continue;
    a.startVec(fc);
    for (Eigen::SparseMatrix<double>::InnerIterator it(h, c); it; ++it) {
      const int fr = p.free_index[it.row()];
      if (fr >= fc) a.insertBack(fr, fc) = it.value();
    }
  }
  a.finalize();
  return a;
}

// CHOLMOD's supernodal factorization runs its assembly on a fixed four OpenMP threads (a
// build-time constant, deaf to OMP_NUM_THREADS); on two cores their barriers made each
// factorization 3-4x slower than one thread. So its calls run with parallel regions kept to
// their calling thread, and the setting is restored after (the element loops' threads).
struct SerialOpenMp {
  SerialOpenMp() : m_levels(omp_get_max_active_levels()) { omp_set_max_active_levels(0); }
  ~SerialOpenMp() { omp_set_max_active_levels(m_levels); }
  SerialOpenMp(const SerialOpenMp&) = delete;
  SerialOpenMp& operator=(const SerialOpenMp&) = delete;

 private:
  int m_levels;
};

// CHOLMOD's supernodal Cholesky factorization, with the fill-reducing ordering and symbolic
// analysis kept while the matrix's pattern stays the same (through a whole solve, as a rule).
class Factorizer {
 public:
  Factorizer() {
    m_llt.cholmod().print = 0;  // an indefinite tangent is expected and handled, not news
    // OpenBLAS, when it is the BLAS that CHOLMOD loaded, spins its own threads: on a busy
    // machine (tests side by side, the element loops' threads) that made solves 5-20x slower.
    static const bool kSingleThreaded = [] {
      using SetThreads = void (*)(int);
      if (auto set = reinterpret_cast<SetThreads>(dlsym(RTLD_DEFAULT, "openblas_set_num_threads")))
        set(1);
      return true;
    }();
    (void)kSingleThreaded;
  }
  bool factor(const Eigen::SparseMatrix<double>& a) {
    const SerialOpenMp serial;
    const int* outer = a.outerIndexPtr();
    const int* inner = a.innerIndexPtr();
    if (m_outer.size() != size_t(a.outerSize() + 1) || m_inner.size() != size_t(a.nonZeros()) ||
        !std::equal(m_outer.begin(), m_outer.end(), outer) ||
        !std::equal(m_inner.begin(), m_inner.end(), inner)) {
      m_llt.analyzePattern(a);
      m_outer.assign(outer, outer + a.outerSize() + 1);
      m_inner.assign(inner, inner + a.nonZeros());
    }
    m_llt.factorize(a);
    return m_llt.info() == Eigen::Success;
  }
  template <class Rhs>
  Eigen::MatrixXd solve(const Rhs& b) const {
    const SerialOpenMp serial;
    return m_llt.solve(b);
  }

 private:
  Eigen::CholmodSupernodalLLT<Eigen::SparseMatrix<double>, Eigen::Lower> m_llt;
  std::vector<int> m_outer, m_inner;
};

// The energy's low-rank part Q diag(coef) Q^T (StaticEnergy::low_rank) on the free coordinates.
struct LowRank {
  Eigen::SparseMatrix<double> q;  // free rows, the terms of nonzero weight
  Eigen::VectorXd coef;
  Eigen::SparseMatrix<double> all_q;  // all rows and terms, as the energy gave them
  Eigen::VectorXd all_coef;
};

// A tangent S + Q diag(coef) Q^T to solve with, S sparse (the lower triangle of the free
// block). The terms of negative weight (a cluster's turning relieves its springs) join S as extra
// unknowns y, with y = coef Q^T dx:
//   [ S    Q_-            ] [dx]   [rhs]
//   [ Q_-^T  -diag(1/coef) ] [ y] = [ 0 ],
// positive definite exactly where the tangent is (its Schur complement is the tangent), and
// as sparse as S with a node per term joined to the points it moves. The positive ones (the
// volume term's, over every surface point) go by Woodbury's identity on that factor.
class Tangent {
 public:
  /// False where the tangent is not positive definite (or not numerically).
  bool factor(const Eigen::SparseMatrix<double>& s, const LowRank& low) {
    m_n = static_cast<int>(s.rows());
    std::vector<int> neg, pos;
    for (int k = 0; k < low.coef.size(); ++k) (low.coef[k] < 0 ? neg : pos).push_back(k);
    m_extra = static_cast<int>(neg.size());
    if (m_extra == 0) {
      if (!m_llt.factor(s)) return false;
    } else {
      std::vector<Eigen::Triplet<double>> t;
      t.reserve(s.nonZeros() + low.q.nonZeros() + m_extra);
      for (int c = 0; c < s.outerSize(); ++c)
        for (Eigen::SparseMatrix<double>::InnerIterator it(s, c); it; ++it)
          t.emplace_back(it.row(), c, it.value());
      for (int j = 0; j < m_extra; ++j) {
        for (Eigen::SparseMatrix<double>::InnerIterator it(low.q, neg[j]); it; ++it)
          t.emplace_back(m_n + j, it.row(), it.value());
        t.emplace_back(m_n + j, m_n + j, -1.0 / low.coef[neg[j]]);
      }
      Eigen::SparseMatrix<double> a(m_n + m_extra, m_n + m_extra);
      a.setFromTriplets(t.begin(), t.end());
      if (!m_llt.factor(a)) return false;
    }
    m_pos_coef.resize(Eigen::Index(pos.size()));
    m_pos.setZero(m_n, Eigen::Index(pos.size()));
    for (size_t j = 0; j < pos.size(); ++j) {
      m_pos_coef[Eigen::Index(j)] = low.coef[pos[j]];
      m_pos.col(Eigen::Index(j)) = low.q.col(pos[j]);
    }
    if (pos.empty()) return true;
    m_pos_w = solve_base(m_pos);
    Eigen::MatrixXd c = m_pos.transpose() * m_pos_w;
    c.diagonal() += m_pos_coef.cwiseInverse();
    m_capacitance.compute(c);
    return m_capacitance.info() == Eigen::Success && m_pos_w.allFinite();
  }
  Eigen::VectorXd solve(const Eigen::VectorXd& rhs) const {
    Eigen::VectorXd dx = solve_base(rhs);
    if (m_pos_coef.size() > 0) dx -= m_pos_w * m_capacitance.solve(m_pos.transpose() * dx);
    return dx;
  }

 private:
  // The factor's solve for the free coordinates (the extra unknowns' right-hand side zero).
  Eigen::MatrixXd solve_base(const Eigen::MatrixXd& b) const {
    if (m_extra == 0) return m_llt.solve(b);
    Eigen::MatrixXd padded = Eigen::MatrixXd::Zero(m_n + m_extra, b.cols());
    padded.topRows(m_n) = b;
    return m_llt.solve(padded).topRows(m_n);
  }
  Factorizer m_llt;
  int m_n = 0, m_extra = 0;
  Eigen::MatrixXd m_pos, m_pos_w;  // the positive terms' columns, and S^-1 of them
  Eigen::VectorXd m_pos_coef;
  Eigen::LLT<Eigen::MatrixXd> m_capacitance;
};

// Whether a rigid motion of the free points costs no energy: the body is not held.
bool moves_freely(const Problem& p, const Eigen::SparseMatrix<double>& h,
                  const Eigen::VectorXd& x) {
  Vec3 c = Vec3::Zero();
  int held = 0;
  for (int i : p.loads.fixed) {
    c += x.segment<3>(3 * i);
    ++held;
  }
  if (held == 0) {
    for (int i = 0; i < p.n; ++i) c += x.segment<3>(3 * i);
    held = p.n;
  }
  c /= held;
  const double scale = h.diagonal().cwiseAbs().maxCoeff();
  if (!(scale > 0)) return true;
  for (int mode = 0; mode < 6; ++mode) {
    Eigen::VectorXd v = Eigen::VectorXd::Zero(3 * p.n);
    double size = 0;
    for (int i = 0; i < p.n; ++i) {
      const Vec3 r = x.segment<3>(3 * i) - c;
      const Vec3 u = mode < 3 ? Vec3(Vec3::Unit(mode)) : Vec3(Vec3::Unit(mode - 3).cross(r));
      for (int a = 0; a < 3; ++a)
        if (p.free_index[3 * i + a] >= 0)
          v(3 * i + a) = u(a);
        else if (std::abs(u(a)) > 1e-12 * (1 + r.norm()))
          goto next_mode;  // a held coordinate would move
      size = std::max(size, v.cwiseAbs().maxCoeff());
    }
    if (size > 0 && (h * v).cwiseAbs().maxCoeff() <= 1e-12 * scale * size) return true;
  next_mode:;
  }
  return false;
}

// Checks the loads against the energy's points and sets which coordinates are free.
void check_and_index(Problem& p, const Eigen::VectorXd& x0, const StaticOptions& options,
                     const std::string& name) {
  const StaticLoads& loads = p.loads;
  const auto check_size = [&](Eigen::Index size, const char* what) {
    if (size != 0 && size != 3 * p.n)
      throw InputError(name, std::string(what) + " has " + std::to_string(size) +
                                 " entries, expected " + std::to_string(3 * p.n));
  };
  if (x0.size() != 3 * p.n)
    throw InputError(name, "the start has " + std::to_string(x0.size()) +
                               " coordinates, expected " + std::to_string(3 * p.n));
  check_size(loads.force.size(), "the force vector");
  check_size(loads.force_start.size(), "the starting force vector");
  if (loads.targets.size() != loads.fixed.size())
    throw InputError(name, "each held point needs one target (" +
                               std::to_string(loads.fixed.size()) + " points, " +
                               std::to_string(loads.targets.size()) + " targets)");
  if (options.load_steps < 1 || options.max_iterations < 1 || !(options.tolerance > 0))
    throw InputError(name,
                     "load steps and iterations must be at least 1 and the tolerance positive");
  std::vector<char> held(3 * p.n, 0);
  auto check_point = [&](int i, const char* what) {
    if (i < 0 || i >= p.n)
      throw InputError(name, std::string(what) + " " + std::to_string(i) + " is not one of the " +
                                 std::to_string(p.n) + " points");
  };
  for (int i : loads.fixed) {
    check_point(i, "held point");
    for (int a = 0; a < 3; ++a) held[3 * i + a] = 1;
  }
  for (int c : loads.fixed_coords) {
    if (c < 0 || c >= 3 * p.n)
      throw InputError(name, "held coordinate " + std::to_string(c) + " is out of range");
    held[c] = 1;
  }
  for (int i : loads.contact_points) check_point(i, "contact point");
  for (const Face& f : loads.contact_faces)
    for (int i : f) check_point(i, "contact face corner");
  for (const StaticSphere& s : loads.spheres)
    if (!(s.radius > 0)) throw InputError(name, "a sphere's radius must be positive");
  p.free_index.assign(3 * p.n, -1);
  for (int c = 0; c < 3 * p.n; ++c)
    if (!held[c]) p.free_index[c] = p.free_count++;
}

// The mean of the points' diagonal stiffness in h0 (the Hessian at the start).
double mean_point_stiffness(const Eigen::SparseMatrix<double>& h0, const std::vector<int>& points) {
  double k = 0;
  for (int i : points)
    k +=
        (h0.coeff(3 * i, 3 * i) + h0.coeff(3 * i + 1, 3 * i + 1) + h0.coeff(3 * i + 2, 3 * i + 2)) /
        3;
  return std::max(k / std::max<size_t>(1, points.size()), 1e-12);
}

// Stiff enough to keep a contact's depth within a few percent of its travel, soft enough for
// Newton: this many times the touched points' own stiffness.
constexpr double kPenaltyOverTissue = 1e2;

// The contact stiffness: the option's, or kPenaltyOverTissue times the mean stiffness of the
// points the samples blend.
double contact_stiffness(const Problem& p, const Eigen::SparseMatrix<double>& h0,
                         const StaticOptions& options) {
  if (options.contact_stiffness > 0) return options.contact_stiffness;
  std::vector<int> corners;
  for (const ContactSample& c : p.samples)
    for (int j = 0; j < c.count; ++j) corners.push_back(c.point[j]);
  return kPenaltyOverTissue * mean_point_stiffness(h0, corners);
}

// One static solve: the loads' increments, each by Newton from a linear predictor.
class StaticSolve {
 public:
  StaticSolve(const Problem& p, const Eigen::VectorXd& x0, const StaticOptions& options,
              const std::string& name)
      : m_p(p), m_x0(x0), m_options(options), m_name(name), m_spheres(p.loads.spheres) {
    m_r.x = x0;
    m_g.resize(3 * p.n);
  }
  StaticResult run();

 private:
  void set_loads(double s, Eigen::VectorXd& x);
  Eigen::VectorXd free_gradient(const Eigen::VectorXd& x, double& residual);
  Eigen::SparseMatrix<double> full_hessian(const Eigen::VectorXd& x, bool project) const;
  LowRank low_rank_at(const Eigen::VectorXd& x, bool project) const;
  Eigen::VectorXd solve_free(Eigen::SparseMatrix<double> a, const LowRank& low,
                             const Eigen::VectorXd& rhs);
  Eigen::VectorXd scatter(const Eigen::VectorXd& x, const Eigen::VectorXd& dx, double alpha) const;
  Eigen::VectorXd newton_step(const Eigen::VectorXd& x, const Eigen::VectorXd& gf, double damping,
                              double& diag_scale, bool& exact);
  bool newton(Eigen::VectorXd& x);
  Eigen::VectorXd predict(double s_next);
  bool increment(double& s, double& ds);

  const Problem& m_p;
  const Eigen::VectorXd& m_x0;
  const StaticOptions& m_options;
  const std::string& m_name;
  StaticResult m_r;
  // The exact tangent's and the projected one's: their patterns differ (the exact one has the
  // clusters' extra unknowns), and each keeps its own symbolic analysis.
  Tangent m_exact, m_projected;
  Eigen::VectorXd m_force;              // at the current load fraction
  std::vector<StaticSphere> m_spheres;  // at the current load fraction
  Eigen::VectorXd m_g;                  // the last gradient of the total energy
  std::vector<Eigen::Triplet<double>> m_contact_h, m_contact_transverse;
  std::vector<Eigen::Triplet<double>> m_self_h, m_self_transverse;  // the self-contact's
};

// Loads at fraction s of the way: the force, the held points' positions, the spheres.
void StaticSolve::set_loads(double s, Eigen::VectorXd& x) {
  const StaticLoads& loads = m_p.loads;
  m_force = loads.force.size() ? Eigen::VectorXd(s * loads.force) : Eigen::VectorXd();
  if (loads.force_start.size()) {
    if (!m_force.size()) m_force = Eigen::VectorXd::Zero(3 * m_p.n);
    m_force += (1 - s) * loads.force_start;
  }
  for (size_t k = 0; k < loads.fixed.size(); ++k) {
    const int i = loads.fixed[k];
    x.segment<3>(3 * i) = m_x0.segment<3>(3 * i) + s * (loads.targets[k] - m_x0.segment<3>(3 * i));
  }
  for (size_t k = 0; k < m_spheres.size(); ++k)
    m_spheres[k].center =
        loads.spheres[k].start + s * (loads.spheres[k].center - loads.spheres[k].start);
}

// The gradient of the total energy at x; returns the free part, and the relative residual.
Eigen::VectorXd StaticSolve::free_gradient(const Eigen::VectorXd& x, double& residual) {
  m_p.energy.gradient(x, m_g);
  if (m_force.size()) m_g -= m_force;
  m_contact_h.clear();
  m_contact_transverse.clear();
  m_r.max_penetration = 0;
  m_r.contact_force = add_contact(m_p, x, m_spheres, m_g, &m_contact_h, &m_contact_transverse,
                                  &m_r.max_penetration);
  m_self_h.clear();
  m_self_transverse.clear();
  if (m_p.self) m_r.self_contacts = m_p.self->add(x, m_g, &m_self_h, &m_self_transverse);
  Eigen::VectorXd gf(m_p.free_count);
  double g_held = 0;
  for (int c = 0; c < 3 * m_p.n; ++c)
    if (m_p.free_index[c] >= 0)
      gf(m_p.free_index[c]) = m_g(c);
    else
      g_held += m_g(c) * m_g(c);
  const double scale =
      (m_force.size() ? m_force.norm() : 0.0) + std::sqrt(g_held) + m_r.contact_force.norm();
  residual = scale > 0 ? gf.norm() / scale : gf.norm();
  return gf;
}

// The Hessian at x (after free_gradient at x, for the contact blocks), projected or exact.
Eigen::SparseMatrix<double> StaticSolve::full_hessian(const Eigen::VectorXd& x,
                                                      bool project) const {
  Eigen::SparseMatrix<double> h = m_p.energy.hessian(x, project);
  // Into the existing entries (a contact sample's corners share a face, so they are coupled
  // already): the pattern stays the one analysed.
  for (const Eigen::Triplet<double>& t : m_contact_h) h.coeffRef(t.row(), t.col()) += t.value();
  if (!project)
    for (const Eigen::Triplet<double>& t : m_contact_transverse)
      h.coeffRef(t.row(), t.col()) += t.value();
  if (!m_self_h.empty()) {
    // Blocks of points far apart on the mesh, outside the energy's pattern: added whole.
    std::vector<Eigen::Triplet<double>> t = m_self_h;
    if (!project) t.insert(t.end(), m_self_transverse.begin(), m_self_transverse.end());
    Eigen::SparseMatrix<double> c(h.rows(), h.cols());
    c.setFromTriplets(t.begin(), t.end());
    h += c;
  }
  return h;
}

// The energy's low-rank part at x: on the free coordinates, and (for the predictor) on all.
LowRank StaticSolve::low_rank_at(const Eigen::VectorXd& x, bool project) const {
  LowRank low;
  low.all_q = m_p.energy.low_rank(x, project, low.all_coef);
  // A term whose weight vanishes adds nothing (and has no 1 / coef).
  std::vector<Eigen::Triplet<double>> t;
  std::vector<double> kept;
  for (int k = 0; k < low.all_q.outerSize(); ++k) {
    if (low.all_coef[k] == 0) continue;
    for (Eigen::SparseMatrix<double>::InnerIterator it(low.all_q, k); it; ++it)
      if (m_p.free_index[it.row()] >= 0)
        t.emplace_back(m_p.free_index[it.row()], int(kept.size()), it.value());
    kept.push_back(low.all_coef[k]);
  }
  low.coef = Eigen::Map<const Eigen::VectorXd>(kept.data(), Eigen::Index(kept.size()));
  low.q.resize(m_p.free_count, low.coef.size());
  low.q.setFromTriplets(t.begin(), t.end());
  return low;
}

// Solves a dx = rhs, shifting a semidefinite a until it factors.
Eigen::VectorXd StaticSolve::solve_free(Eigen::SparseMatrix<double> a, const LowRank& low,
                                        const Eigen::VectorXd& rhs) {
  constexpr int kShifts = 8;            // shifts of 1e-8 .. 1e-1 of the mean diagonal
  constexpr double kFirstShift = 1e-8;  // below any physical stiffness of the body
  const double mean_diag = a.diagonal().mean();
  for (int attempt = 0; attempt < kShifts; ++attempt) {
    if (m_projected.factor(a, low)) {
      Eigen::VectorXd dx = m_projected.solve(rhs);
      if (dx.allFinite()) return dx;
    }
    for (int c = 0; c < m_p.free_count; ++c)
      a.coeffRef(c, c) += kFirstShift * std::pow(10.0, attempt) * mean_diag;
  }
  throw InputError(m_name,
                   "the static system would not factor: the body is not held firmly enough");
}

Eigen::VectorXd StaticSolve::scatter(const Eigen::VectorXd& x, const Eigen::VectorXd& dx,
                                     double alpha) const {
  Eigen::VectorXd y = x;
  for (int c = 0; c < 3 * m_p.n; ++c)
    if (m_p.free_index[c] >= 0) y(c) += alpha * dx(m_p.free_index[c]);
  return y;
}

// Shifts of an indefinite exact tangent tried before the projected one: 1e-6 .. 1e-2 of its
// mean diagonal.
constexpr int kExactShifts = 5;
constexpr double kFirstExactShift = 1e-6;

// The Newton direction at x: the exact tangent where it is positive definite (near a stable
// equilibrium: quadratic convergence) and no damping is on, else the projected one plus the
// damping (always a descent direction).
Eigen::VectorXd StaticSolve::newton_step(const Eigen::VectorXd& x, const Eigen::VectorXd& gf,
                                         double damping, double& diag_scale, bool& exact) {
  // The damping's scale: the first tangent's mean diagonal.
  const auto set_scale = [&](const Eigen::SparseMatrix<double>& a) {
    if (diag_scale == 0) diag_scale = std::max(a.diagonal().cwiseAbs().mean(), 1e-300);
  };
  Eigen::VectorXd dx;
  exact = false;
  {
    // The exact tangent plus the damping, and where it is indefinite, shifted further by
    // growing multiples of its mean diagonal until it factors: it keeps the clusters' rotation
    // coupling, which the projected tangent drops (a cluster's turning then looks as stiff as
    // its springs, and Newton crawls along it).
    Eigen::SparseMatrix<double> a = free_block(m_p, full_hessian(x, false));
    set_scale(a);
    const LowRank low = low_rank_at(x, false);
    double shift = 0;
    for (int attempt = 0; attempt <= kExactShifts && !exact; ++attempt) {
      const double next =
          attempt == 0 ? damping : std::max(10 * shift, kFirstExactShift * diag_scale);
      if (next != shift)
        for (int c = 0; c < m_p.free_count; ++c) a.coeffRef(c, c) += next - shift;
      shift = next;
      dx.resize(0);
      if (m_exact.factor(a, low)) dx = m_exact.solve(-gf);
      exact = dx.size() && dx.allFinite() && gf.dot(dx) < 0;
    }
  }
  if (exact) return dx;
  const LowRank low = low_rank_at(x, true);
  Eigen::SparseMatrix<double> a = free_block(m_p, full_hessian(x, true));
  set_scale(a);
  for (int c = 0; c < m_p.free_count; ++c) a.coeffRef(c, c) += damping;
  return solve_free(a, low, -gf);
}

// Newton from x at the current loads; true when it reaches the tolerance. Where the full
// step does not decrease the energy enough (past a buckling point, say), a damping term
// (Levenberg-Marquardt: the projected tangent plus d I) shortens and turns the steps toward
// steepest descent, so the solve goes downhill to a stable state; it fades as steps succeed.
bool StaticSolve::newton(Eigen::VectorXd& x) {
  constexpr int kBacktracks = 12;   // halvings of a step: down to 1/4096 of it
  constexpr double kArmijo = 1e-4;  // sufficient decrease, the usual choice (Nocedal-Wright)
  constexpr double kRoundingSlack = 1e-12;  // near the solution the energy's change drops below
                                            // its rounding error
  double damping = 0, diag_scale = 0;
  for (int it = 0; it < m_options.max_iterations && m_r.iterations < m_options.max_total_iterations;
       ++it) {
    if (m_p.self) m_p.self->find_pairs(x);
    const Eigen::VectorXd gf = free_gradient(x, m_r.residual);
    if (!std::isfinite(m_r.residual)) return false;
    if (m_r.residual <= m_options.tolerance || gf.size() == 0) return true;
    bool exact = false;
    const Eigen::VectorXd dx = newton_step(x, gf, damping, diag_scale, exact);
    ++m_r.iterations;
    // A step no longer than the self-contact lets the surface go without passing through.
    double alpha =
        m_p.self ? m_p.self->safe_step(x, scatter(Eigen::VectorXd::Zero(x.size()), dx, 1.0)) : 1.0;
    const double e0 = total_energy(m_p, x, m_force, m_spheres), slope = gf.dot(dx);
    const double full = alpha;
    bool accepted = false;
    for (int ls = 0; ls < kBacktracks; ++ls, alpha *= 0.5) {
      Eigen::VectorXd trial = scatter(x, dx, alpha);
      const double e = total_energy(m_p, trial, m_force, m_spheres);
      if (std::isfinite(e) && e <= e0 + kArmijo * alpha * slope + kRoundingSlack * std::abs(e0) &&
          !(m_p.self && m_p.self->crosses(trial))) {
        x = std::move(trial);
        accepted = true;
        break;
      }
    }
    logger().trace("{}: Newton {} residual {:.3e} {} tangent, damping {:.1e}, step {}", m_name,
                   m_r.iterations, m_r.residual, exact ? "exact" : "projected",
                   damping / diag_scale, accepted ? alpha : 0.0);
    // Levenberg-Marquardt's schedule: fade after full steps, grow after short or failed ones.
    if (accepted && alpha == full) {
      damping = damping < 1e-6 * diag_scale ? 0.0 : damping / 10;
    } else if (accepted) {
      damping = std::max(4 * damping, 1e-4 * diag_scale);
    } else {
      damping = std::max(16 * damping, 1e-2 * diag_scale);
      if (damping > 1e10 * diag_scale) return false;  // no descent left
    }
  }
  free_gradient(x, m_r.residual);
  return m_r.residual <= m_options.tolerance;
}

// Predictor: the linear response to the increment to s_next, from the last equilibrium
// (where the energy is finite), so points next to moved ones move with them.
Eigen::VectorXd StaticSolve::predict(double s_next) {
  if (m_p.self) m_p.self->find_pairs(m_r.x);
  double unused;
  Eigen::VectorXd trial = m_r.x;
  set_loads(s_next, trial);
  const Eigen::VectorXd gf = free_gradient(m_r.x, unused);  // new loads at the old positions
  const Eigen::SparseMatrix<double> h = full_hessian(m_r.x, true);
  const LowRank low = low_rank_at(m_r.x, true);
  Eigen::VectorXd lift = Eigen::VectorXd::Zero(3 * m_p.n);
  for (int c = 0; c < 3 * m_p.n; ++c)
    if (m_p.free_index[c] < 0) lift(c) = trial(c) - m_r.x(c);
  Eigen::VectorXd coupled = h * lift;
  if (low.all_coef.size() > 0)
    coupled += low.all_q * low.all_coef.cwiseProduct(low.all_q.transpose() * lift);
  Eigen::VectorXd rhs(m_p.free_count);
  for (int c = 0; c < 3 * m_p.n; ++c)
    if (m_p.free_index[c] >= 0) rhs(m_p.free_index[c]) = -(gf(m_p.free_index[c]) + coupled(c));
  Eigen::VectorXd predicted = scatter(trial, solve_free(free_block(m_p, h), low, rhs), 1.0);
  if (m_p.self) {
    // A predictor that could take the surface through itself is not used.
    if (m_p.self->safe_step(m_r.x, predicted - m_r.x) < 1 || m_p.self->crosses(predicted))
      predicted = trial;
  }
  if (!std::isfinite(total_energy(m_p, predicted, m_force, m_spheres))) predicted = trial;
  return predicted;
}

// One increment from s by ds: true to go on, false when the solve stops here.
bool StaticSolve::increment(double& s, double& ds) {
  constexpr int kHalvings = 4;  // an increment halves at most to 1/16 of the first
  const double s_next = std::min(1.0, s + ds);
  Eigen::VectorXd predicted = predict(s_next);
  const bool ok =
      std::isfinite(total_energy(m_p, predicted, m_force, m_spheres)) && newton(predicted);
  if (!ok && m_r.iterations >= m_options.max_total_iterations) {
    if (m_options.warn)
      logger().warn(
          "{}: stopped unconverged at load fraction {:.3g} after {} Newton iterations (residual "
          "{:.2e})",
          m_name, s_next, m_r.iterations, m_r.residual);
    m_r.x = predicted;
    m_r.converged = false;
    return false;
  }
  if (ok || ds < 1.0 / ((1 << kHalvings) * m_options.load_steps)) {
    if (!ok && m_options.warn)
      logger().warn(
          "{}: load fraction {:.3g} stopped after {} Newton iterations at residual {:.2e}", m_name,
          s_next, m_r.iterations, m_r.residual);
    m_r.x = predicted;
    m_r.converged = ok;
    s = s_next;
    if (ok) ds = std::min(1.0 / m_options.load_steps, 2 * ds);
  } else {
    ds /= 2;
    set_loads(s, m_r.x);
    logger().debug("{}: load increment halved to {:.3g} at fraction {:.3g}", m_name, ds, s);
  }
  return true;
}

StaticResult StaticSolve::run() {
  // Increments of the load, halved where one fails (an element would invert, or Newton stalls).
  double s = 0, ds = 1.0 / m_options.load_steps;
  set_loads(0, m_r.x);
  while (s < 1 && increment(s, ds)) {
  }
  m_p.energy.gradient(m_r.x, m_g);
  if (m_force.size()) m_g -= m_force;
  m_r.reactions.resize(m_p.loads.fixed.size());
  for (size_t k = 0; k < m_p.loads.fixed.size(); ++k)
    m_r.reactions[k] = -m_g.segment<3>(3 * m_p.loads.fixed[k]);
  return m_r;
}

}  // namespace

StaticResult solve_static(const StaticEnergy& energy, const StaticLoads& loads,
                          const Eigen::VectorXd& x0, const StaticOptions& options,
                          const std::string& name) {
  Problem p{energy, loads, energy.num_points(), {}, 0, 0, {}, nullptr};
  check_and_index(p, x0, options, name);
  p.samples = contact_samples(loads);
  const Eigen::SparseMatrix<double> h0 = energy.hessian(x0, true);
  if (moves_freely(p, h0, x0))
    throw InputError(
        name,
        "the body is not held: with these fixed points it could move or turn freely (hold at least "
        "three points that are not on one line, or give the model return springs)");
  if (!loads.spheres.empty()) p.kc = contact_stiffness(p, h0, options);
  if (!loads.self_contact.faces.empty()) {
    std::vector<int> corners;
    for (const Face& f : loads.self_contact.faces)
      corners.insert(corners.end(), f.begin(), f.end());
    const double k = options.contact_stiffness > 0
                         ? options.contact_stiffness
                         : kPenaltyOverTissue * mean_point_stiffness(h0, corners);
    p.self = std::make_unique<SelfContact>(loads.self_contact, x0, k);
  }
  return StaticSolve(p, x0, options, name).run();
}

}  // namespace medspring
