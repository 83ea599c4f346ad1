#include "bullet_peer.hpp"

#include <BulletSoftBody/btDefaultSoftBodySolver.h>
#include <BulletSoftBody/btSoftBodyHelpers.h>
#include <BulletSoftBody/btSoftBodyRigidBodyCollisionConfiguration.h>
#include <BulletSoftBody/btSoftRigidDynamicsWorld.h>
#include <btBulletDynamicsCommon.h>

#include <fmt/format.h>

#include <set>

#include "medspring/mesh/topology.hpp"
#include "solver_bench.hpp"

namespace medspring::bench {

struct BulletSoftBody::Impl {
  btSoftBodyRigidBodyCollisionConfiguration config;
  btCollisionDispatcher dispatcher{&config};
  btDbvtBroadphase broadphase;
  btSequentialImpulseConstraintSolver solver;
  btDefaultSoftBodySolver soft_solver;
  std::unique_ptr<btSoftRigidDynamicsWorld> world;
  btSoftBody* body = nullptr;
  double dt = 1e-3, time = 0;
  std::vector<int> pushed;
  std::vector<btVector3> rest;  // for the return forces
  double k_return = 4.0;        // N/m, medspring's default return springs
  btVector3 push_per_node{0, 0, 0};
  int pole = 0;
  btVector3 pole_rest{0, 0, 0};
};

BulletSoftBody::BulletSoftBody(const TriMesh& mesh, int iterations, double dt)
    : m(std::make_unique<Impl>()) {
  m->dt = dt;
  m->world = std::make_unique<btSoftRigidDynamicsWorld>(&m->dispatcher, &m->broadphase, &m->solver,
                                                        &m->config, &m->soft_solver);
  btSoftBodyWorldInfo& info = m->world->getWorldInfo();
  info.m_gravity.setZero();
  info.air_density = 0;
  info.m_sparsesdf.Initialize();
  std::vector<btScalar> v;
  for (const Vec3& p : mesh.vertices)
    v.insert(v.end(), {btScalar(p.x()), btScalar(p.y()), btScalar(p.z())});
  std::vector<int> t;
  for (const Face& f : mesh.faces) t.insert(t.end(), {f[0], f[1], f[2]});
  m->body = btSoftBodyHelpers::CreateFromTriMesh(info, v.data(), t.data(), mesh.num_faces(), false);
  btSoftBody::Material* mat = m->body->m_materials[0];
  mat->m_kLST = 0.5;
  mat->m_kAST = 0.5;
  // Bending links: across each vertex, between opposite neighbours of its ring.
  const MeshTopology topo = build_topology(mesh);
  std::set<std::pair<int, int>> seen;
  for (const auto& e : topo.edges) seen.insert({e[0], e[1]});
  for (int a = 0; a < mesh.num_vertices(); ++a) {
    const auto& ring = topo.one_ring[a];
    const int n = static_cast<int>(ring.size());
    for (int k = 0; k < n / 2; ++k) {
      int p = ring[k], q = ring[(k + n / 2) % n];
      if (p > q) std::swap(p, q);
      if (seen.insert({p, q}).second) m->body->appendLink(p, q, mat);
    }
  }
  m->body->m_cfg.piterations = iterations;
  m->body->m_cfg.kDP = 0.01;
  m->body->m_cfg.kMT = 0.05;  // pose matching: the nearest thing Bullet has to return springs
  m->body->m_cfg.collisions = 0;
  m->body->setTotalMass(0.15, false);
  m->body->setPose(false, true);
  m->world->addSoftBody(m->body);
  for (int i = 0; i < m->body->m_nodes.size(); ++i) m->rest.push_back(m->body->m_nodes[i].m_x);
}

BulletSoftBody::~BulletSoftBody() {
  if (m->world && m->body) m->world->removeSoftBody(m->body);
  delete m->body;
}

void BulletSoftBody::set_push(const Vec3& c, double radius, const Vec3& force) {
  m->pushed.clear();
  double best = 1e300;
  for (int i = 0; i < m->body->m_nodes.size(); ++i) {
    const btVector3& x = m->body->m_nodes[i].m_x;
    const double d = (Vec3(x.x(), x.y(), x.z()) - c).norm();
    if (d <= radius) m->pushed.push_back(i);
    if (d < best) {
      best = d;
      m->pole = i;
    }
  }
  if (m->pushed.empty()) m->pushed.push_back(m->pole);
  m->pole_rest = m->body->m_nodes[m->pole].m_x;
  // Bullet works in millimetres here: newtons become kg mm / s^2 (x 1000).
  const Vec3 f = 1e3 * force / static_cast<double>(m->pushed.size());
  m->push_per_node = btVector3(btScalar(f.x()), btScalar(f.y()), btScalar(f.z()));
}

void BulletSoftBody::step() {
  // Return springs, as medspring's model has: Bullet has none, so without them the push would
  // just carry the whole body away. In millimetres, F = -k[N/m] dx[mm] comes out in kg mm/s^2.
  for (int i = 0; i < m->body->m_nodes.size(); ++i)
    m->body->addForce(-btScalar(m->k_return) * (m->body->m_nodes[i].m_x - m->rest[i]), i);
  m->time += m->dt;  // the push as at the step's end, as medspring's tools apply it
  const btScalar press = btScalar(press_factor(m->time));
  for (int i : m->pushed) m->body->addForce(press * m->push_per_node, i);
  m->world->stepSimulation(btScalar(m->dt), 0, btScalar(m->dt));
}

std::string BulletSoftBody::settings() const {
  const btSoftBody::Config& c = m->body->m_cfg;
  const btSoftBody::Material* mat = m->body->m_materials[0];
  return fmt::format(
      "btDefaultSoftBodySolver (CPU, one thread), {} position iterations, kLST {:g}, kAST {:g}, "
      "kDP {:g}, kMT {:g} (pose matching), links on the edges and bending links, total mass "
      "{:g} kg, return forces {:g} N/m, collisions off, dt {:g} s, Bullet {}.{:02d}",
      c.piterations, mat->m_kLST, mat->m_kAST, c.kDP, c.kMT, m->body->getTotalMass(), m->k_return,
      m->dt, btGetVersion() / 100, btGetVersion() % 100);
}

int BulletSoftBody::links() const {
  return m->body->m_links.size();
}

double BulletSoftBody::pole_displacement_mm() const {
  return (m->body->m_nodes[m->pole].m_x - m->pole_rest).length();
}

}  // namespace medspring::bench
