#include "medspring/fem/tet_mesh.hpp"

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cctype>
#include <cerrno>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>
#include <thread>
#include <unordered_map>
#include <unordered_set>

#include "medspring/core/error.hpp"
#include "medspring/core/log.hpp"
#include "medspring/core/staged_output.hpp"
#include "medspring/mesh/self_intersection.hpp"
#include "medspring/mesh/topology.hpp"
#include "medspring/mesh/tri_mesh.hpp"

extern char** environ;

namespace fs = std::filesystem;

namespace medspring {

namespace {

// The faces of a positively oriented tet, counter-clockwise seen from outside; face k is the
// one opposite node k.
constexpr int kTetFaces[4][3] = {{1, 2, 3}, {0, 3, 2}, {0, 1, 3}, {0, 2, 1}};

using Triple = std::array<int, 3>;

struct TripleHash {
  size_t operator()(const Triple& k) const {
    std::uint64_t h = static_cast<std::uint32_t>(k[0]);
    h = h * 0x9E3779B97F4A7C15ull ^ static_cast<std::uint32_t>(k[1]);
    h = h * 0x9E3779B97F4A7C15ull ^ static_cast<std::uint32_t>(k[2]);
    return static_cast<size_t>(h ^ (h >> 31));
  }
};

Triple sorted_triple(const Face& f) {
  Triple s = f;
  std::sort(s.begin(), s.end());
  return s;
}

// The rotation of f that starts at its smallest index: equal for equally oriented triangles.
Face canonical_rotation(const Face& f) {
  const int k = f[0] < f[1] ? (f[0] < f[2] ? 0 : 2) : (f[1] < f[2] ? 1 : 2);
  return {f[k], f[(k + 1) % 3], f[(k + 2) % 3]};
}

std::uint64_t edge_key(int a, int b) {
  return (static_cast<std::uint64_t>(static_cast<std::uint32_t>(a)) << 32) |
         static_cast<std::uint32_t>(b);
}

Face tet_face(const Tet& t, int k) {
  return {t[kTetFaces[k][0]], t[kTetFaces[k][1]], t[kTetFaces[k][2]]};
}

double det6(const Vec3& a, const Vec3& b, const Vec3& c, const Vec3& d) {
  return (b - a).dot((c - a).cross(d - a));
}

std::string tet_text(int t, const Tet& tet) {
  return "tet " + std::to_string(t) + " (" + std::to_string(tet[0]) + ", " +
         std::to_string(tet[1]) + ", " + std::to_string(tet[2]) + ", " + std::to_string(tet[3]) +
         ")";
}

std::string face_text(const Face& f) {
  return "(" + std::to_string(f[0]) + ", " + std::to_string(f[1]) + ", " + std::to_string(f[2]) +
         ")";
}

// The tets' faces grouped by their node sets: sorting keeps equal triangles together and is
// several times faster than a hash map of this size. Face id f is face f % 4 of tet f / 4.
struct FaceEntry {
  Triple key;
  int id;
};

std::vector<FaceEntry> grouped_faces(const std::vector<Tet>& tets) {
  std::vector<FaceEntry> entries(tets.size() * 4);
  for (size_t t = 0; t < tets.size(); ++t)
    for (int k = 0; k < 4; ++k) {
      const int id = static_cast<int>(4 * t + k);
      entries[id] = {sorted_triple(tet_face(tets[t], k)), id};
    }
  std::sort(entries.begin(), entries.end(), [](const FaceEntry& a, const FaceEntry& b) {
    return a.key < b.key || (a.key == b.key && a.id < b.id);
  });
  return entries;
}

// Calls group(begin, end) for each run of entries with the same key.
template <class F>
void for_each_group(const std::vector<FaceEntry>& entries, F&& group) {
  for (size_t i = 0; i < entries.size();) {
    size_t j = i + 1;
    while (j < entries.size() && entries[j].key == entries[i].key) ++j;
    group(i, j);
    i = j;
  }
}

// The faces used once, in the order of their tets.
std::vector<Face> faces_used_once(const std::vector<Tet>& tets,
                                  const std::vector<FaceEntry>& entries) {
  std::vector<char> once(entries.size(), 0);
  for_each_group(entries, [&](size_t i, size_t j) {
    if (j - i == 1) once[entries[i].id] = 1;
  });
  std::vector<Face> boundary;
  for (size_t id = 0; id < once.size(); ++id)
    if (once[id]) boundary.push_back(tet_face(tets[id / 4], static_cast<int>(id % 4)));
  return boundary;
}

// ---- TetGen as a program ----

// The executable `program` on PATH, or empty.
fs::path find_on_path(const std::string& program) {
  const char* path = std::getenv("PATH");
  if (!path) return {};
  std::stringstream dirs(path);
  std::string dir;
  while (std::getline(dirs, dir, ':')) {
    if (dir.empty()) continue;  // the current folder: never where a package installs
    const fs::path candidate = fs::path(dir) / program;
    std::error_code ec;
    if (fs::is_regular_file(candidate, ec) && access(candidate.c_str(), X_OK) == 0)
      return candidate;
  }
  return {};
}

// A fresh folder under the system's temporary directory, removed with everything in it when
// this object dies, on success and on error alike.
class TemporaryFolder {
 public:
  explicit TemporaryFolder(const std::string& name) {
    static std::atomic<unsigned> counter{0};
    std::error_code ec;
    const fs::path base = fs::temp_directory_path(ec);
    if (ec) throw InputError(name, "no temporary folder to run TetGen in (" + ec.message() + ")");
    const auto now = std::chrono::steady_clock::now().time_since_epoch().count();
    for (int attempt = 0; attempt < 100; ++attempt) {
      const fs::path p =
          base / ("medspring-tetgen-" + std::to_string(getpid()) + "-" + std::to_string(counter++) +
                  "-" + std::to_string(now % 1000000007));
      if (fs::create_directory(p, ec)) {
        m_path = p;
        return;
      }
    }
    throw InputError(name,
                     "cannot create a temporary folder in " + base.string() + " to run TetGen in");
  }
  ~TemporaryFolder() {
    std::error_code ec;
    fs::remove_all(m_path, ec);
  }
  TemporaryFolder(const TemporaryFolder&) = delete;
  TemporaryFolder& operator=(const TemporaryFolder&) = delete;
  const fs::path& path() const { return m_path; }

 private:
  fs::path m_path;
};

struct ProcessResult {
  bool timed_out = false;
  int status = 0;  // as waitpid reports it
};

// Runs argv[0] with its output (both streams) in `log`, killing it after timeout_s.
ProcessResult run_process(const std::vector<std::string>& argv, const fs::path& log,
                          double timeout_s, const std::string& name) {
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&actions, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&actions, 1, 2);
  posix_spawnattr_t attr;
  posix_spawnattr_init(&attr);
  sigset_t none;
  sigemptyset(&none);
  posix_spawnattr_setsigmask(&attr, &none);
  posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETSIGMASK);
  std::vector<char*> args;
  for (const std::string& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, argv[0].c_str(), &actions, &attr, args.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  posix_spawnattr_destroy(&attr);
  if (rc != 0) throw InputError(name, "cannot start " + argv[0] + " (" + std::strerror(rc) + ")");

  ProcessResult result;
  const auto start = std::chrono::steady_clock::now();
  // Short naps first: small meshes take milliseconds, and polling costs nothing while TetGen runs.
  auto nap = std::chrono::microseconds(500);
  for (;;) {
    const pid_t r = waitpid(pid, &result.status, WNOHANG);
    if (r == pid) return result;
    if (r < 0 && errno != EINTR) {
      kill(pid, SIGKILL);
      throw InputError(
          name, std::string("lost track of TetGen's process (") + std::strerror(errno) + ")");
    }
    const double elapsed =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (elapsed > timeout_s) {
      kill(pid, SIGKILL);
      while (waitpid(pid, &result.status, 0) < 0 && errno == EINTR) {
      }
      result.timed_out = true;
      return result;
    }
    std::this_thread::sleep_for(nap);
    nap = std::min(nap * 2, std::chrono::microseconds(20000));
  }
}

// The last `count` non-empty lines of a file, joined by " | " for a one-line message.
std::string last_lines(const fs::path& file, int count) {
  std::ifstream in(file);
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);) {
    // Noise of TetGen's way of stopping (an uncaught int), not a reason.
    if (line.find("terminate called after throwing") != std::string::npos) continue;
    while (!line.empty() && std::isspace(static_cast<unsigned char>(line.back()))) line.pop_back();
    if (line.empty()) continue;
    if (line.size() > 200) line = line.substr(0, 200) + "...";
    lines.push_back(line);
  }
  std::string s;
  for (size_t i = lines.size() > static_cast<size_t>(count) ? lines.size() - count : 0;
       i < lines.size(); ++i)
    s += (s.empty() ? "" : " | ") + lines[i];
  return s.empty() ? "(no output)" : s;
}

// TetGen's first warning, without its advice lines.
std::string first_warning(const fs::path& log) {
  std::ifstream in(log);
  for (std::string line; std::getline(in, line);)
    if (line.rfind("Warning:", 0) == 0) {
      line.erase(0, line.find_first_not_of(" ", 8));
      return "TetGen: " + line;
    }
  return "TetGen gave no warning";
}

// Numbers out of a TetGen output file (.node, .ele), skipping '#' comments.
class TetgenFileReader {
 public:
  TetgenFileReader(const fs::path& file, const std::string& name) : m_file(file), m_name(name) {
    std::ifstream in(file, std::ios::binary);
    if (!in) throw InputError(m_name, "TetGen finished but wrote no " + file.filename().string());
    std::ostringstream ss;
    ss << in.rdbuf();
    m_text = ss.str();
  }

  long next_int(const char* what) {
    skip_space();
    char* end = nullptr;
    errno = 0;
    const long v = std::strtol(m_text.c_str() + m_pos, &end, 10);
    if (end == m_text.c_str() + m_pos || errno == ERANGE || v < std::numeric_limits<int>::min() ||
        v > std::numeric_limits<int>::max())
      fail(what);
    m_pos = end - m_text.c_str();
    return v;
  }

  double next_double(const char* what) {
    skip_space();
    char* end = nullptr;
    const double v = std::strtod(m_text.c_str() + m_pos, &end);
    if (end == m_text.c_str() + m_pos || !std::isfinite(v)) fail(what);
    m_pos = end - m_text.c_str();
    return v;
  }

  [[noreturn]] void fail(const std::string& what) const {
    const long line =
        1 + std::count(m_text.begin(), m_text.begin() + std::min(m_pos, m_text.size()), '\n');
    throw InputError(m_name, "TetGen's output " + m_file.filename().string() +
                                 " is unreadable: expected " + what + " at line " +
                                 std::to_string(line));
  }

 private:
  void skip_space() {
    while (m_pos < m_text.size()) {
      const char c = m_text[m_pos];
      if (c == '#') {
        const size_t eol = m_text.find('\n', m_pos);
        m_pos = eol == std::string::npos ? m_text.size() : eol;
      } else if (std::isspace(static_cast<unsigned char>(c))) {
        ++m_pos;
      } else {
        break;
      }
    }
  }

  fs::path m_file;
  std::string m_name;
  std::string m_text;
  size_t m_pos = 0;
};

std::vector<Vec3> read_tetgen_nodes(const fs::path& file, const std::string& name) {
  TetgenFileReader r(file, name);
  const long n = r.next_int("the number of nodes");
  const long dim = r.next_int("the dimension");
  const long attributes = r.next_int("the number of attributes");
  const long markers = r.next_int("the number of boundary markers");
  if (n < 0 || dim != 3 || attributes < 0 || markers < 0 || markers > 1)
    r.fail("a 3-d node header");
  std::vector<Vec3> nodes(n);
  for (long i = 0; i < n; ++i) {
    // -z: TetGen numbers from zero, so the index is the position.
    if (r.next_int("a node index") != i) r.fail("node index " + std::to_string(i));
    for (int d = 0; d < 3; ++d) nodes[i][d] = r.next_double("a coordinate");
    for (long a = 0; a < attributes; ++a) r.next_double("a node attribute");
    for (long m = 0; m < markers; ++m) r.next_int("a boundary marker");
  }
  return nodes;
}

std::vector<Tet> read_tetgen_tets(const fs::path& file, int num_nodes, const std::string& name) {
  TetgenFileReader r(file, name);
  const long n = r.next_int("the number of tets");
  const long corners = r.next_int("the nodes per tet");
  const long attributes = r.next_int("the number of attributes");
  if (n < 0 || corners != 4 || attributes < 0) r.fail("a header of linear tets");
  std::vector<Tet> tets(n);
  for (long t = 0; t < n; ++t) {
    if (r.next_int("a tet index") != t) r.fail("tet index " + std::to_string(t));
    for (int k = 0; k < 4; ++k) {
      const long v = r.next_int("a node index");
      if (v < 0 || v >= num_nodes) r.fail("a node index below " + std::to_string(num_nodes));
      tets[t][k] = static_cast<int>(v);
    }
    for (long a = 0; a < attributes; ++a) r.next_double("a tet attribute");
  }
  return tets;
}

// Writes the surface as a TetGen .smesh: nodes and triangular facets, no holes, no regions.
void write_smesh(const fs::path& file, const std::vector<Vec3>& points,
                 const std::vector<Face>& faces, const std::string& name) {
  std::string s;
  s.reserve(points.size() * 64 + faces.size() * 24 + 64);
  char buf[128];
  s += std::to_string(points.size()) + " 3 0 0\n";
  for (size_t i = 0; i < points.size(); ++i) {
    // %.17g: every double survives the round trip, so TetGen's nodes equal the input exactly.
    std::snprintf(buf, sizeof buf, "%zu %.17g %.17g %.17g\n", i, points[i].x(), points[i].y(),
                  points[i].z());
    s += buf;
  }
  s += std::to_string(faces.size()) + " 0\n";
  for (const Face& f : faces)
    s += "3 " + std::to_string(f[0]) + " " + std::to_string(f[1]) + " " + std::to_string(f[2]) +
         "\n";
  s += "0\n0\n";
  std::ofstream out(file, std::ios::binary);
  out.write(s.data(), static_cast<std::streamsize>(s.size()));
  out.close();
  if (!out) throw InputError(name, "cannot write TetGen's input " + file.string());
}

// A number for a message: %g, not std::to_string's fixed six decimals.
std::string number_text(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%g", v);
  return buf;
}

std::string fixed_number(double v) {
  // TetGen reads -q's numbers as digits and a point only: no exponent.
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.6f", v);
  return buf;
}

void check_options(const TetgenOptions& o, const std::string& name) {
  if (!(o.max_radius_edge > 1.0) || !std::isfinite(o.max_radius_edge))
    throw InputError(name,
                     "TetGen's max_radius_edge must be above 1 (1.1 or more terminates), got " +
                         number_text(o.max_radius_edge));
  if (!(o.min_dihedral_deg >= 0 && o.min_dihedral_deg < 70))
    throw InputError(
        name,
        "TetGen's min_dihedral_deg must be in [0, 70) degrees (a regular tet has 70.5), got " +
            number_text(o.min_dihedral_deg));
  if (!std::isfinite(o.max_volume))
    throw InputError(name, "TetGen's max_volume must be finite (<= 0 for no bound)");
  if (!(o.timeout_s > 0) || !std::isfinite(o.timeout_s))
    throw InputError(name, "TetGen's timeout_s must be a positive number of seconds, got " +
                               number_text(o.timeout_s));
}

// The surface must bound a solid: TetGen fills what a closed, manifold, non-intersecting
// surface encloses and fails, hangs or fills the wrong region otherwise.
void check_surface(const std::vector<Vec3>& points, const std::vector<Face>& faces,
                   const std::string& name) {
  TriMesh mesh;
  mesh.vertices = points;
  mesh.faces = faces;
  const std::string bad = validate_indices(mesh);
  if (!bad.empty()) throw InputError(name, "cannot be tetrahedralized: " + bad);
  const TopologyReport r = check_topology(mesh);
  if (!r.closed || !r.manifold || !r.oriented) {
    std::string p = r.problems();
    throw InputError(
        name, "is not a closed manifold surface (" + p + "); TetGen meshes only the inside of one");
  }
  if (r.isolated_vertices) {
    std::vector<char> on_face(points.size(), 0);
    for (const Face& f : faces)
      for (int v : f) on_face[v] = 1;
    const auto first = std::find(on_face.begin(), on_face.end(), 0) - on_face.begin();
    throw InputError(name, std::to_string(r.isolated_vertices) +
                               " of its points are on no face (the first: point " +
                               std::to_string(first) +
                               "); every point must be on the surface to stay a node");
  }
  const auto crossing = find_self_intersections(mesh, 1);
  if (!crossing.empty())
    throw InputError(name, "intersects itself (faces " + std::to_string(crossing[0].first) +
                               " and " + std::to_string(crossing[0].second) +
                               " cross); TetGen needs a surface that does not");
}

}  // namespace

double tet_volume(const TetMesh& mesh, int t) {
  const Tet& k = mesh.tets[t];
  return det6(mesh.nodes[k[0]], mesh.nodes[k[1]], mesh.nodes[k[2]], mesh.nodes[k[3]]) / 6.0;
}

TetQuality tet_quality(const TetMesh& mesh) {
  TetQuality q;
  q.tets = mesh.num_tets();
  if (q.tets == 0) return q;
  q.min_volume = std::numeric_limits<double>::infinity();
  q.min_dihedral_deg = std::numeric_limits<double>::infinity();
  std::unordered_set<std::uint64_t> edges;
  edges.reserve(mesh.tets.size() * 2);
  double edge_sum = 0;
  for (int t = 0; t < q.tets; ++t) {
    const Tet& k = mesh.tets[t];
    const Vec3 x[4] = {mesh.nodes[k[0]], mesh.nodes[k[1]], mesh.nodes[k[2]], mesh.nodes[k[3]]};
    const Vec3 a = x[1] - x[0], b = x[2] - x[0], c = x[3] - x[0];
    const double det = a.dot(b.cross(c));
    q.volume += det / 6;
    q.min_volume = std::min(q.min_volume, det / 6);

    double shortest = std::numeric_limits<double>::infinity();
    for (int i = 0; i < 4; ++i)
      for (int j = i + 1; j < 4; ++j) {
        const double len = (x[j] - x[i]).norm();
        shortest = std::min(shortest, len);
        if (edges.insert(edge_key(std::min(k[i], k[j]), std::max(k[i], k[j]))).second)
          edge_sum += len;
      }
    // Circumcentre relative to x0: (|a|^2 b x c + |b|^2 c x a + |c|^2 a x b) / (2 det).
    const Vec3 r =
        a.squaredNorm() * b.cross(c) + b.squaredNorm() * c.cross(a) + c.squaredNorm() * a.cross(b);
    const double radius =
        det != 0 ? r.norm() / (2 * std::abs(det)) : std::numeric_limits<double>::infinity();
    q.max_radius_edge = std::max(q.max_radius_edge, radius / shortest);

    // The dihedral angle at the edge two faces share is pi less the angle of their outward normals.
    Vec3 n[4];
    for (int f = 0; f < 4; ++f) {
      const Vec3& p = x[kTetFaces[f][0]];
      n[f] = (x[kTetFaces[f][1]] - p).cross(x[kTetFaces[f][2]] - p).normalized();
    }
    for (int f = 0; f < 4; ++f)
      for (int g = f + 1; g < 4; ++g) {
        const double cosine = std::clamp(n[f].dot(n[g]), -1.0, 1.0);
        const double angle = 180.0 - std::acos(cosine) * 180.0 / M_PI;
        q.min_dihedral_deg = std::min(q.min_dihedral_deg, angle);
        q.max_dihedral_deg = std::max(q.max_dihedral_deg, angle);
      }
  }
  q.mean_edge = edge_sum / static_cast<double>(edges.size());
  return q;
}

std::vector<Face> boundary_faces(const std::vector<Tet>& tets, int num_nodes) {
  for (const Tet& t : tets)
    for (int v : t) MEDSPRING_ASSERT(v >= 0 && v < num_nodes, "tet node index out of range");
  return faces_used_once(tets, grouped_faces(tets));
}

std::string validate_tet_mesh(const TetMesh& mesh) {
  const int n = mesh.num_nodes();
  if (mesh.tets.empty()) return "no tets";
  for (int i = 0; i < n; ++i)
    if (!mesh.nodes[i].allFinite()) return "node " + std::to_string(i) + " is not finite";
  if (mesh.surface_points < 0 || mesh.surface_points > n)
    return "surface_points " + std::to_string(mesh.surface_points) + " is outside [0, " +
           std::to_string(n) + "]";
  for (int t = 0; t < mesh.num_tets(); ++t) {
    const Tet& k = mesh.tets[t];
    for (int i = 0; i < 4; ++i) {
      if (k[i] < 0 || k[i] >= n)
        return tet_text(t, k) + " has node index " + std::to_string(k[i]) + " outside [0, " +
               std::to_string(n) + ")";
      for (int j = 0; j < i; ++j)
        if (k[i] == k[j]) return tet_text(t, k) + " repeats node " + std::to_string(k[i]);
    }
    const double v = tet_volume(mesh, t);
    if (!(v > 0))
      return tet_text(t, k) + (v < 0 ? " is inverted" : " has zero volume") + " (volume " +
             number_text(v) + ")";
  }

  // A face is inside (two tets, one on each side, so seen with opposite orientations) or on
  // the boundary (one tet).
  const std::vector<FaceEntry> entries = grouped_faces(mesh.tets);
  std::string shared;
  for_each_group(entries, [&](size_t i, size_t j) {
    if (!shared.empty() || j - i == 1) return;
    const int s = entries[i].id, t = entries[i + 1].id;
    if (j - i > 2)
      shared = "face " + face_text(entries[i].key) + " is on " + std::to_string(j - i) + " tets";
    else if (canonical_rotation(tet_face(mesh.tets[s / 4], s % 4)) ==
             canonical_rotation(tet_face(mesh.tets[t / 4], t % 4)))
      shared = "tets " + std::to_string(s / 4) + " and " + std::to_string(t / 4) +
               " overlap: both lie on the same side of face " + face_text(entries[i].key);
  });
  if (!shared.empty()) return shared;
  const std::vector<Face> boundary = faces_used_once(mesh.tets, entries);

  // Closed and manifold: each boundary edge once in each direction.
  std::unordered_map<std::uint64_t, int> directed;
  directed.reserve(boundary.size() * 4);
  for (const Face& f : boundary)
    for (int i = 0; i < 3; ++i) ++directed[edge_key(f[i], f[(i + 1) % 3])];
  for (const auto& [key, count] : directed) {
    const int a = static_cast<int>(key >> 32), b = static_cast<int>(key & 0xffffffffu);
    const std::string e = "boundary edge (" + std::to_string(a) + ", " + std::to_string(b) + ")";
    if (count > 1)
      return e + " is traversed the same way by " + std::to_string(count) +
             " boundary faces (not manifold)";
    auto back = directed.find(edge_key(b, a));
    if (back == directed.end()) return e + " is on one boundary face only (boundary not closed)";
  }

  // The stored boundary must be the tets' boundary, oriented outward.
  if (mesh.boundary.size() != boundary.size())
    return "boundary lists " + std::to_string(mesh.boundary.size()) + " faces, the tets have " +
           std::to_string(boundary.size());
  std::unordered_set<Triple, TripleHash> outward;
  outward.reserve(boundary.size() * 2);
  for (const Face& f : boundary) outward.insert(canonical_rotation(f));
  for (size_t i = 0; i < mesh.boundary.size(); ++i)
    if (!outward.count(canonical_rotation(mesh.boundary[i])))
      return "boundary face " + std::to_string(i) + " " + face_text(mesh.boundary[i]) +
             " is not a face of one tet oriented outward";
  return "";
}

TetMesh box_tet_mesh(const Vec3& lo, const Vec3& hi, const Vec3i& cells) {
  const std::string input = "box mesh";
  if ((cells.array() < 1).any())
    throw InputError(input, "needs at least one cell along each axis, got " +
                                std::to_string(cells.x()) + " x " + std::to_string(cells.y()) +
                                " x " + std::to_string(cells.z()));
  if (!lo.allFinite() || !hi.allFinite() || !(hi.array() > lo.array()).all())
    throw InputError(input, "needs finite corners with hi above lo along every axis");
  const std::int64_t nx = cells.x() + 1, ny = cells.y() + 1, nz = cells.z() + 1;
  if (nx * ny * nz > std::numeric_limits<int>::max() / 2)
    throw InputError(input, "has too many nodes for int indices");

  TetMesh mesh;
  mesh.nodes.reserve(nx * ny * nz);
  // Exact end points: the last node of an axis is hi itself, not lo + n * (hi - lo) / n.
  auto coord = [](double l, double h, int i, int n) { return i == n ? h : l + (h - l) * i / n; };
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i)
        mesh.nodes.emplace_back(coord(lo.x(), hi.x(), i, cells.x()),
                                coord(lo.y(), hi.y(), j, cells.y()),
                                coord(lo.z(), hi.z(), k, cells.z()));

  // Kuhn: one tet per path from corner (0,0,0) to (1,1,1) along the axes in the order of a
  // permutation. Every cube is cut the same way, so cut faces meet across cells. An even
  // permutation gives det +1, an odd one -1 (then two nodes swap).
  const int perms[6][3] = {{0, 1, 2}, {1, 2, 0}, {2, 0, 1}, {0, 2, 1}, {2, 1, 0}, {1, 0, 2}};
  const int step[3] = {1, static_cast<int>(nx), static_cast<int>(nx * ny)};
  mesh.tets.reserve(6 * static_cast<size_t>(cells.prod()));
  for (int k = 0; k < cells.z(); ++k)
    for (int j = 0; j < cells.y(); ++j)
      for (int i = 0; i < cells.x(); ++i) {
        const int v0 = i + static_cast<int>(nx) * (j + static_cast<int>(ny) * k);
        for (int p = 0; p < 6; ++p) {
          const int v1 = v0 + step[perms[p][0]];
          const int v2 = v1 + step[perms[p][1]];
          const int v3 = v2 + step[perms[p][2]];
          mesh.tets.push_back(p < 3 ? Tet{v0, v1, v2, v3} : Tet{v0, v2, v1, v3});
        }
      }
  mesh.boundary = boundary_faces(mesh.tets, mesh.num_nodes());
  mesh.surface_points = 0;
  return mesh;
}

namespace {

// TetGen's command line for `input` (a .smesh), run through stdbuf where it is there.
std::vector<std::string> tetgen_command(const fs::path& tetgen, const fs::path& input,
                                        const TetgenOptions& options) {
  std::vector<std::string> argv;
  // TetGen stops on errors by an uncaught exception (abort), which drops whatever printf had
  // buffered, its reason included; stdbuf makes its output line-buffered so the log keeps it.
  const fs::path stdbuf = find_on_path("stdbuf");
  if (!stdbuf.empty()) argv = {stdbuf.string(), "-oL", "-eL"};
  argv.push_back(tetgen.string());
  // -p: mesh the PLC; -z: number from zero; -F: no .face/.edge files (the boundary comes from
  // the tets); -J: keep unused points. TetGen writes the input points first, in order, but by
  // default drops those it merged (duplicates, or closer than its tolerance -T) and shifts the
  // rest down; with -J a merged point stays in place, unused, and is reported below. No -Q:
  // the log is short and holds the stage TetGen stopped in.
  argv.push_back("-pzFJ");
  argv.push_back("-q" + fixed_number(options.max_radius_edge) + "/" +
                 fixed_number(options.min_dihedral_deg));
  if (options.max_volume > 0) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "-a%.17g", options.max_volume);
    argv.push_back(buf);
  }
  if (!options.split_boundary) argv.push_back("-Y");
  argv.push_back(input.string());
  return argv;
}

// Throws unless TetGen finished by itself with status 0.
void check_tetgen_run(const ProcessResult& run, const fs::path& log, const TetgenOptions& options,
                      const std::string& name) {
  if (run.timed_out)
    throw InputError(name,
                     "TetGen did not finish within timeout_s = " + number_text(options.timeout_s) +
                         " s and was stopped (raise max_volume or timeout_s); its last output: " +
                         last_lines(log, 4));
  if (!WIFEXITED(run.status) || WEXITSTATUS(run.status) != 0) {
    const std::string how = WIFSIGNALED(run.status)
                                ? "stopped by signal " + std::to_string(WTERMSIG(run.status)) +
                                      " (" + strsignal(WTERMSIG(run.status)) + ")"
                                : "exit status " + std::to_string(WEXITSTATUS(run.status));
    throw InputError(name, "TetGen failed (" + how + "); its last output: " + last_lines(log, 6));
  }
}

// The promise of the header: the input points are the first nodes, in order, each on a tet.
void check_input_points_first(const TetMesh& mesh, const std::vector<Vec3>& points,
                              const fs::path& log, const std::string& name) {
  if (mesh.nodes.size() < points.size())
    throw InputError(name, "TetGen returned " + std::to_string(mesh.nodes.size()) + " nodes for " +
                               std::to_string(points.size()) + " input points");
  double scale = 0;
  for (const Vec3& p : points) scale = std::max(scale, p.cwiseAbs().maxCoeff());
  const double tolerance = 1e-12 * std::max(scale, std::numeric_limits<double>::min());
  for (size_t i = 0; i < points.size(); ++i)
    if ((mesh.nodes[i] - points[i]).cwiseAbs().maxCoeff() > tolerance) {
      std::ostringstream s;
      s.precision(17);
      s << "TetGen's node " << i << " (" << mesh.nodes[i].transpose() << ") is not input point "
        << i << " (" << points[i].transpose()
        << "): the input points are not the mesh's first nodes";
      throw InputError(name, s.str());
    }
  // TetGen merges duplicate or nearly coincident points; the dropped one would be a free node.
  std::vector<char> used(mesh.nodes.size(), 0);
  for (const Tet& t : mesh.tets)
    for (int v : t) used[v] = 1;
  for (int i = 0; i < mesh.num_nodes(); ++i)
    if (!used[i])
      throw InputError(
          name, i < mesh.surface_points
                    ? "input point " + std::to_string(i) +
                          " is on no tet: TetGen merged it with a duplicate or very close point (" +
                          first_warning(log) + ")"
                    : "TetGen's node " + std::to_string(i) + " is on no tet");
}

// The tets fill exactly what the surface encloses, and (without boundary splitting) their
// boundary is the input's triangles.
void check_fills_the_surface(const TetMesh& mesh, const std::vector<Vec3>& points,
                             const std::vector<Face>& faces, const TetgenOptions& options,
                             const std::string& name) {
  // Steiner points on the surface lie in its triangles' planes, so only rounding separates the
  // volumes.
  TriMesh surface;
  surface.vertices = points;
  surface.faces = faces;
  const double enclosed = std::abs(signed_volume(surface));
  double filled = 0;
  for (int t = 0; t < mesh.num_tets(); ++t) filled += tet_volume(mesh, t);
  if (std::abs(filled - enclosed) > 1e-8 * enclosed)
    throw InputError(name, "TetGen's tets fill a volume of " + number_text(filled) +
                               ", the surface encloses " + number_text(enclosed));
  if (options.split_boundary) return;
  std::unordered_set<Triple, TripleHash> input_faces;
  for (const Face& f : faces) input_faces.insert(sorted_triple(f));
  bool same = mesh.boundary.size() == faces.size();
  for (size_t i = 0; same && i < mesh.boundary.size(); ++i)
    same = input_faces.count(sorted_triple(mesh.boundary[i])) > 0;
  if (!same)
    throw InputError(
        name, "TetGen changed the surface's triangles although split_boundary is false (-Y): " +
                  std::to_string(mesh.boundary.size()) + " boundary faces for " +
                  std::to_string(faces.size()) + " input faces");
}

}  // namespace

TetMesh tetrahedralize(const std::vector<Vec3>& points, const std::vector<Face>& faces,
                       const TetgenOptions& options, const std::string& name) {
  check_options(options, name);
  check_surface(points, faces, name);
  const fs::path tetgen = find_on_path("tetgen");
  if (tetgen.empty())
    throw InputError(name,
                     "TetGen's program `tetgen` is not on PATH; install the Debian package tetgen");

  TemporaryFolder folder(name);
  const fs::path input = folder.path() / "surface.smesh";
  write_smesh(input, points, faces, name);
  const fs::path log = folder.path() / "tetgen.log";
  const auto start = std::chrono::steady_clock::now();
  const ProcessResult run =
      run_process(tetgen_command(tetgen, input, options), log, options.timeout_s, name);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  check_tetgen_run(run, log, options, name);

  TetMesh mesh;
  mesh.nodes = read_tetgen_nodes(folder.path() / "surface.1.node", name);
  mesh.tets = read_tetgen_tets(folder.path() / "surface.1.ele", mesh.num_nodes(), name);
  mesh.surface_points = static_cast<int>(points.size());
  check_input_points_first(mesh, points, log, name);
  for (int t = 0; t < mesh.num_tets(); ++t)
    if (tet_volume(mesh, t) < 0) std::swap(mesh.tets[t][2], mesh.tets[t][3]);
  mesh.boundary = boundary_faces(mesh.tets, mesh.num_nodes());
  const std::string problem = validate_tet_mesh(mesh);
  if (!problem.empty()) throw InputError(name, "TetGen's mesh fails the check: " + problem);
  check_fills_the_surface(mesh, points, faces, options, name);
  logger().debug("TetGen: {} surface points, {} faces -> {} nodes, {} tets in {:.3f} s",
                 points.size(), faces.size(), mesh.num_nodes(), mesh.num_tets(), seconds);
  return mesh;
}

void write_tet_vtk(const std::string& path, const TetMesh& mesh,
                   const std::vector<Vec3>* node_vectors, const std::string& vector_name) {
  if (node_vectors && node_vectors->size() != mesh.nodes.size())
    throw InputError(path, "cannot be written: " + std::to_string(node_vectors->size()) +
                               " node vectors for " + std::to_string(mesh.nodes.size()) + " nodes");
  if (node_vectors &&
      (vector_name.empty() || std::any_of(vector_name.begin(), vector_name.end(), [](char c) {
         return std::isspace(static_cast<unsigned char>(c));
       })))
    throw InputError(
        path, "cannot be written: the vector name \"" + vector_name + "\" must be one word (VTK)");

  std::string s;
  s.reserve(mesh.nodes.size() * (node_vectors ? 140 : 70) + mesh.tets.size() * 40 + 256);
  char buf[32];
  auto number = [&](double v) {
    // Shortest text that reads back as the same double.
    const auto r = std::to_chars(buf, buf + sizeof buf, v);
    s.append(buf, r.ptr);
  };
  auto vec = [&](const Vec3& v) {
    number(v.x());
    s += ' ';
    number(v.y());
    s += ' ';
    number(v.z());
    s += '\n';
  };
  s += "# vtk DataFile Version 3.0\nmedspring tetrahedral mesh\nASCII\nDATASET UNSTRUCTURED_GRID\n";
  s += "POINTS " + std::to_string(mesh.nodes.size()) + " double\n";
  for (const Vec3& p : mesh.nodes) vec(p);
  s += "CELLS " + std::to_string(mesh.tets.size()) + " " + std::to_string(5 * mesh.tets.size()) +
       "\n";
  for (const Tet& t : mesh.tets)
    s += "4 " + std::to_string(t[0]) + " " + std::to_string(t[1]) + " " + std::to_string(t[2]) +
         " " + std::to_string(t[3]) + "\n";
  s += "CELL_TYPES " + std::to_string(mesh.tets.size()) + "\n";
  for (size_t t = 0; t < mesh.tets.size(); ++t) s += "10\n";  // VTK_TETRA
  if (node_vectors) {
    s += "POINT_DATA " + std::to_string(mesh.nodes.size()) + "\nVECTORS " + vector_name +
         " double\n";
    for (const Vec3& v : *node_vectors) vec(v);
  }
  write_file_atomic(path, s);
}

}  // namespace medspring
