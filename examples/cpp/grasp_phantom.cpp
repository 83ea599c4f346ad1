// Builds a model of medspring's kidney phantom through the library, grasps its front, pulls it
// 5 mm out and steps at 1 kHz for a simulated second, printing the reaction force.
#include <algorithm>
#include <cstdio>
#include <medspring/medspring.hpp>

int main() {
  try {
    // The phantom CT and a seed inside its kidney (LPS mm), then the hybrid model of the organ.
    const medspring::KidneyPhantom phantom = medspring::make_kidney_phantom();
    medspring::Tissue tissue(medspring::model_from_image(phantom.ct, phantom.center_lps));
    std::printf("medspring %s: %d points (%d on the surface), %zu triangles\n",
                medspring::version(), tissue.points(), tissue.surface_points(),
                tissue.triangles().size());

    // Forceps on the most anterior surface point (LPS: anterior is -y), pulled 5 mm out.
    const auto x = tissue.positions_mm();
    int front = 0;
    for (int i = 1; i < tissue.surface_points(); ++i)
      if (x(i, 1) < x(front, 1)) front = i;
    const medspring::Vec3 at = x.row(front).transpose();
    const int jaws = tissue.grasp(at, 4.0);
    for (int ms = 1; ms <= 1000; ++ms) {  // 1 kHz for one simulated second
      tissue.move_tool(jaws, at + medspring::Vec3(0, -5.0 * std::min(1.0, ms / 250.0), 0));
      tissue.step();
      if (ms % 250 == 0) {
        const medspring::Vec3 f = tissue.tool_force_n(jaws);
        std::printf("t = %.3f s: reaction force (%.4f, %.4f, %.4f) N\n", tissue.time_s(), f.x(),
                    f.y(), f.z());
      }
    }
    return tissue.tool_force_n(jaws).y() > 0 ? 0 : 1;  // the kidney pulls the forceps back (+y)
  } catch (const medspring::InputError& e) {
    std::fprintf(stderr, "error: %s\n", e.what());
    return 2;
  }
}
