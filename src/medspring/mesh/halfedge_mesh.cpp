#include "medspring/mesh/halfedge_mesh.hpp"

#include <string>
#include <unordered_map>

#include "medspring/core/error.hpp"

namespace medspring {

HalfEdgeMesh::HalfEdgeMesh(const TriMesh& mesh) : m_pos(mesh.vertices) {
  const int nf = mesh.num_faces();
  m_out.assign(m_pos.size(), -1);
  m_fh.assign(nf, -1);
  std::unordered_map<std::uint64_t, int> directed;  // (a, b) -> half-edge a->b
  directed.reserve(static_cast<size_t>(nf) * 3);
  auto key = [](int a, int b) {
    return (static_cast<std::uint64_t>(a) << 32) | static_cast<std::uint32_t>(b);
  };
  m_to.reserve(static_cast<size_t>(nf) * 3);
  for (int f = 0; f < nf; ++f) {
    int hs[3];
    for (int k = 0; k < 3; ++k) {
      const int a = mesh.faces[f][k], b = mesh.faces[f][(k + 1) % 3];
      if (directed.count(key(a, b)))
        throw InputError("mesh", "edge " + std::to_string(a) + "-" + std::to_string(b) +
                                     " is used twice in the same direction; expected a "
                                     "consistently oriented 2-manifold");
      auto it = directed.find(key(b, a));
      int h;
      if (it != directed.end()) {
        h = it->second ^ 1;
        if (m_face[h] >= 0)
          throw InputError("mesh", "edge " + std::to_string(a) + "-" + std::to_string(b) +
                                       " has more than two faces");
      } else {
        h = new_edge();
        m_to[h ^ 1] = a;
      }
      m_to[h] = b;
      m_face[h] = f;
      directed[key(a, b)] = h;
      hs[k] = h;
      m_out[a] = h;
    }
    set_face(f, hs[0], hs[1], hs[2]);
  }
  for (size_t h = 0; h < m_face.size(); ++h)
    if (m_face[h] < 0)
      throw InputError("mesh", "has a boundary edge " + std::to_string(m_to[h ^ 1]) + "-" +
                                   std::to_string(m_to[h]) + "; expected a closed surface");
  // Each vertex's faces must form one fan: circulating from out(v) must visit all of them.
  std::vector<int> face_count(m_pos.size(), 0);
  for (const Face& t : mesh.faces)
    for (int v : t) ++face_count[v];
  for (size_t v = 0; v < m_pos.size(); ++v) {
    if (m_out[v] < 0) continue;
    int n = 0, h = m_out[v];
    do {
      ++n;
      h = next(twin(h));
    } while (h != m_out[v] && n <= face_count[v]);
    if (n != face_count[v])
      throw InputError("mesh", "vertex " + std::to_string(v) +
                                   " is non-manifold (its faces form more than one fan)");
  }
}

int HalfEdgeMesh::new_edge() {
  const int h = static_cast<int>(m_to.size());
  m_to.resize(h + 2, -1);
  m_next.resize(h + 2, -1);
  m_face.resize(h + 2, -1);
  return h;
}

void HalfEdgeMesh::set_face(int f, int h0, int h1, int h2) {
  m_next[h0] = h1;
  m_next[h1] = h2;
  m_next[h2] = h0;
  m_face[h0] = m_face[h1] = m_face[h2] = f;
  m_fh[f] = h0;
}

TriMesh HalfEdgeMesh::to_mesh(std::vector<int>* vertex_map) const {
  TriMesh m;
  std::vector<int> id(m_pos.size(), -1);
  for (size_t v = 0; v < m_pos.size(); ++v)
    if (m_out[v] >= 0) {
      id[v] = m.num_vertices();
      m.vertices.push_back(m_pos[v]);
      if (vertex_map) vertex_map->push_back(static_cast<int>(v));
    }
  for (int h : m_fh)
    if (h >= 0) m.faces.push_back({id[from(h)], id[to(h)], id[to(next(h))]});
  return m;
}

int HalfEdgeMesh::valence(int v) const {
  int n = 0, h = m_out[v];
  do {
    ++n;
    h = next(twin(h));
  } while (h != m_out[v]);
  return n;
}

void HalfEdgeMesh::one_ring(int v, std::vector<int>& ring) const {
  ring.clear();
  // next(twin(h)) turns clockwise; walking prev's twin turns counter-clockwise.
  int h = m_out[v];
  do {
    ring.push_back(to(h));
    h = twin(prev(h));
  } while (h != m_out[v]);
}

Vec3 HalfEdgeMesh::face_normal_of(int h) const {
  const Vec3& a = m_pos[from(h)];
  const Vec3 n = (m_pos[to(h)] - a).cross(m_pos[to(next(h))] - a);
  const double len = n.norm();
  return len > 0 ? Vec3(n / len) : Vec3::Zero();
}

Vec3 HalfEdgeMesh::vertex_normal(int v) const {
  Vec3 n = Vec3::Zero();
  int h = m_out[v];
  do {
    const Vec3& a = m_pos[v];
    n += (m_pos[to(h)] - a).cross(m_pos[to(next(h))] - a);
    h = next(twin(h));
  } while (h != m_out[v]);
  const double len = n.norm();
  return len > 0 ? Vec3(n / len) : Vec3::Zero();
}

int HalfEdgeMesh::find_halfedge(int a, int b) const {
  int h = m_out[a];
  do {
    if (to(h) == b) return h;
    h = next(twin(h));
  } while (h != m_out[a]);
  return -1;
}

int HalfEdgeMesh::split(int e) {
  return split(e, 0.5 * (m_pos[m_to[2 * e]] + m_pos[m_to[2 * e + 1]]));
}

int HalfEdgeMesh::split(int e, const Vec3& p) {
  // Before: h0 a->b in face f0 (a, b, c); t0 b->a in face f1 (b, a, d).
  const int h0 = 2 * e, t0 = 2 * e + 1;
  const int h1 = next(h0), h2 = next(h1), t1 = next(t0), t2 = next(t1);
  const int a = to(t0), b = to(h0), c = to(h1), d = to(t1);
  const int f0 = face(h0), f1 = face(t0);
  const int m = static_cast<int>(m_pos.size());
  m_pos.push_back(p);
  m_out.push_back(-1);
  const int f2 = static_cast<int>(m_fh.size()), f3 = f2 + 1;
  m_fh.resize(f2 + 2, -1);
  const int mb = new_edge(), mc = new_edge(), md = new_edge();  // half-edges m->b, m->c, m->d
  m_to[h0] = m;                                                 // a->m
  m_to[mb] = b;                                                 // m->b
  m_to[mb ^ 1] = m;                                             // b->m
  m_to[mc] = c;                                                 // m->c
  m_to[mc ^ 1] = m;                                             // c->m
  m_to[md] = d;                                                 // m->d
  m_to[md ^ 1] = m;                                             // d->m
  set_face(f0, h0, mc, h2);                                     // (a, m, c)
  set_face(f2, mb, h1, mc ^ 1);                                 // (m, b, c)
  set_face(f1, t0, t1, md ^ 1);                                 // (m, a, d), t0 is now m->a
  set_face(f3, mb ^ 1, md, t2);                                 // (b, m, d)
  m_out[m] = mb;
  m_out[b] = mb ^ 1;
  (void)a;
  return m;
}

bool HalfEdgeMesh::can_collapse(int h) const {
  const int a = from(h), b = to(h);
  const int c = to(next(h)), d = to(next(twin(h)));
  if (c == d) return false;
  if (valence(c) <= 3 || valence(d) <= 3) return false;
  // Link condition: the only common neighbours of a and b are c and d.
  int ha = m_out[a];
  do {
    const int u = to(ha);
    if (u != b && u != c && u != d && find_halfedge(b, u) >= 0) return false;
    ha = next(twin(ha));
  } while (ha != m_out[a]);
  return valence(a) + valence(b) - 4 >= 3;
}

void HalfEdgeMesh::collapse(int h, const Vec3& p) {
  const int a = from(h), b = to(h);
  const int h1 = next(h), h2 = next(h1);               // b->c, c->a in face f0
  const int t = twin(h), t1 = next(t), t2 = next(t1);  // b->a, a->d, d->b in face f1
  const int c = to(h1), d = to(t1);
  const int f0 = face(h), f1 = face(t);

  // Every half-edge into a now ends at b.
  int o = m_out[a];
  do {
    m_to[twin(o)] = b;
    o = next(twin(o));
  } while (o != m_out[a]);

  // Face f0 goes: h1 (b->c) takes the place of twin(h2) (a->c, now b->c) in its face.
  auto replace = [&](int keep, int gone) {
    const int g = face(gone);
    const int gn = next(gone), gp = prev(gone);
    m_next[gp] = keep;
    m_next[keep] = gn;
    m_face[keep] = g;
    if (m_fh[g] == gone) m_fh[g] = keep;
  };
  replace(h1, twin(h2));
  // Face f1 goes: t2 (d->b) takes the place of twin(t1) (d->a, now d->b).
  replace(t2, twin(t1));

  m_out[b] = h1;
  m_out[c] = twin(h1);
  m_out[d] = t2;
  m_pos[b] = p;
  // Kill a, edges a-b, c-a, a-d, and faces f0, f1.
  m_out[a] = -1;
  for (int dead : {h, h2, t1}) {
    m_to[dead] = m_to[dead ^ 1] = -1;
    m_face[dead] = m_face[dead ^ 1] = -1;
  }
  m_fh[f0] = m_fh[f1] = -1;
}

bool HalfEdgeMesh::can_flip(int e) const {
  const int h = 2 * e, t = 2 * e + 1;
  const int a = to(t), b = to(h), c = to(next(h)), d = to(next(t));
  if (c == d || valence(a) <= 3 || valence(b) <= 3) return false;
  return find_halfedge(c, d) < 0;
}

void HalfEdgeMesh::flip(int e) {
  const int h = 2 * e, t = 2 * e + 1;
  const int h1 = next(h), h2 = next(h1), t1 = next(t), t2 = next(t1);
  const int a = to(t), b = to(h), c = to(h1), d = to(t1);
  const int f0 = face(h), f1 = face(t);
  if (m_out[a] == h) m_out[a] = t1;
  if (m_out[b] == t) m_out[b] = h1;
  m_to[h] = c;              // d->c
  m_to[t] = d;              // c->d
  set_face(f0, h2, t1, h);  // (c, a, d)
  set_face(f1, t2, h1, t);  // (d, b, c)
}

}  // namespace medspring
