// model.json: a SpringModel written and read back keeps every number, per-spring oddities
// included; family parameters keep each spring's share; bad documents are refused with an
// InputError that names the field at fault.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>

#include "expect_input_error.hpp"
#include "medspring/core/error.hpp"
#include "medspring/mesh/icosphere.hpp"
#include "medspring/model/model_io.hpp"
#include "medspring/model/spring_forces.hpp"
#include "medspring/model/surface_model.hpp"
#include "test_support.hpp"

using namespace medspring;
using medspring::test::expect_input_error;
using medspring::test::TempDir;

namespace {

// A surface model with the oddities a file must carry: one spring whose damper is not its
// stiffness's share, one with an offset, and (from the icosphere's valence-5 vertices)
// angular springs at half the nominal parameters.
SpringModel odd_model(int level = 2) {
  SpringModel m = build_surface_model(make_icosphere(level, 30.0));
  int structural = 0;
  for (Spring& s : m.springs) {
    if (s.family != SpringFamily::Structural) continue;
    if (structural == 0) s.damping *= 3.0;
    if (structural == 1) s.offset = Vec3(1e-4, -2e-4, 3.5e-4);
    ++structural;
  }
  m.point_damping[5] = 0.123;  // not mass-proportional
  return m;
}

// The springs of one family, in model order (a file groups springs by family).
std::vector<Spring> family_springs(const SpringModel& m, SpringFamily f) {
  std::vector<Spring> out;
  for (const Spring& s : m.springs)
    if (s.family == f) out.push_back(s);
  return out;
}

void expect_rel(double got, double want, const std::string& what) {
  EXPECT_LE(std::abs(got - want), 1e-15 * std::max(std::abs(want), 1e-300))
      << what << ": " << got << " vs " << want;
}

void expect_same_model(const SpringModel& a, const SpringModel& b) {
  ASSERT_EQ(a.num_points(), b.num_points());
  EXPECT_EQ(a.surface_points, b.surface_points);
  EXPECT_EQ(a.rest_positions, b.rest_positions);  // exact: JSON keeps every digit
  EXPECT_EQ(a.mass, b.mass);
  EXPECT_EQ(a.point_damping, b.point_damping);
  EXPECT_EQ(a.surface_faces, b.surface_faces);
  EXPECT_EQ(a.damper_mode, b.damper_mode);
  EXPECT_EQ(a.clusters, b.clusters);
  ASSERT_EQ(a.springs.size(), b.springs.size());
  for (int f = 0; f < kSpringFamilies; ++f) {
    const SpringFamily fam = static_cast<SpringFamily>(f);
    EXPECT_EQ(a.families[f].stiffness, b.families[f].stiffness) << family_name(fam);
    EXPECT_EQ(a.families[f].damping, b.families[f].damping) << family_name(fam);
    const auto sa = family_springs(a, fam), sb = family_springs(b, fam);
    ASSERT_EQ(sa.size(), sb.size()) << family_name(fam);
    for (size_t k = 0; k < sa.size(); ++k) {
      const std::string at = std::string(family_name(fam)) + " spring " + std::to_string(k);
      ASSERT_EQ(sa[k].count, sb[k].count) << at;
      EXPECT_EQ(sa[k].family, sb[k].family) << at;
      for (int p = 0; p < sa[k].count; ++p) {
        EXPECT_EQ(sa[k].points[p], sb[k].points[p]) << at;
        EXPECT_EQ(sa[k].weights[p], sb[k].weights[p]) << at;
      }
      EXPECT_EQ(sa[k].rest, sb[k].rest) << at;
      EXPECT_EQ(sa[k].offset, sb[k].offset) << at;
      EXPECT_EQ(sa[k].cluster, sb[k].cluster) << at;
      if (sa[k].cluster >= 0) {
        EXPECT_EQ(sa[k].rest_vector, sb[k].rest_vector) << at;
      }
      expect_rel(sb[k].stiffness, sa[k].stiffness, at + " stiffness");
      expect_rel(sb[k].damping, sa[k].damping, at + " damping");
    }
  }
}

// A small model's document, for the error tests to break.
nlohmann::json small_doc() {
  return model_to_json(build_surface_model(make_icosphere(1, 30.0)));
}

}  // namespace

TEST(ModelIo, JsonRoundTripKeepsEverything) {
  const SpringModel m = odd_model();
  const SpringModel back = model_from_json(model_to_json(m), "model.json");
  expect_same_model(m, back);
  EXPECT_EQ(validate_model(back), "");
}

TEST(ModelIo, PerSpringOdditiesSurvive) {
  // The comparison above groups by family; check the oddities themselves by value too.
  const SpringModel m = odd_model();
  const SpringModel back = model_from_json(model_to_json(m), "model.json");
  const auto s0 = family_springs(m, SpringFamily::Structural),
             b0 = family_springs(back, SpringFamily::Structural);
  ASSERT_GE(b0.size(), 2u);
  EXPECT_NEAR(b0[0].damping / b0[0].stiffness, 3.0 * 0.02 / 40.0, 1e-15);
  EXPECT_NEAR(b0[1].damping / b0[1].stiffness, 0.02 / 40.0, 1e-15);
  EXPECT_EQ(b0[1].offset, Vec3(1e-4, -2e-4, 3.5e-4));
  // Angular springs at the twelve valence-5 vertices stay at half the nominal stiffness.
  int half = 0;
  for (const Spring& s : family_springs(back, SpringFamily::Angular))
    if (std::abs(s.stiffness - 10.0) < 1e-12) {
      ++half;
      EXPECT_NEAR(s.damping, 0.005, 1e-15);
    }
  EXPECT_EQ(half, 12 * 5);
  // Return springs keep their anchors (the offset) and zero rest length.
  for (const Spring& s : family_springs(back, SpringFamily::Return)) {
    EXPECT_EQ(s.rest, 0.0);
    EXPECT_EQ(s.offset, -back.rest_positions.segment<3>(3 * s.points[0]));
  }
  EXPECT_EQ(back.point_damping[5], 0.123);
}

TEST(ModelIo, SpringClustersRoundTrip) {
  SpringModel m = odd_model(1);
  m.clusters = 2;
  int k = 0;
  for (Spring& s : m.springs)
    if (s.family == SpringFamily::Structural && k < 10) {
      s.cluster = k++ % 2;
      s.rest_vector = s.vector(m.rest_positions);  // odd_model moved one offset after building
    }
  ASSERT_EQ(validate_model(m), "");
  const nlohmann::json doc = model_to_json(m);
  EXPECT_EQ(doc["clusters"], 2);
  EXPECT_TRUE(doc["families"]["structural"]["springs"].contains("cluster"));
  EXPECT_FALSE(doc["families"]["angular"]["springs"].contains("cluster"));  // only where used
  const SpringModel back = model_from_json(doc, "model.json");
  expect_same_model(m, back);  // cluster ids and rest vectors (recomputed from the rest positions)
  // A cluster id beyond "clusters", or a count that is not a count, names the field.
  nlohmann::json bad = doc;
  bad["families"]["structural"]["springs"]["cluster"][3] = 2;
  expect_input_error([&] { model_from_json(bad, "m.json"); },
                     {"families.structural.springs.cluster[3]", "below"});
  bad = doc;
  bad["clusters"] = -1;
  expect_input_error([&] { model_from_json(bad, "m.json"); }, {"m.json: clusters"});
}

// Files written before the glossary's names ("frames" and a spring's "frame" for clusters, the
// family "spoke" for ties) read as the same model.
TEST(ModelIo, TheOlderWordsStillRead) {
  SpringModel m = odd_model(1);
  m.clusters = 1;
  const int n = m.num_points();
  Spring tie = make_spring({{0, 1.0}, {n - 1, -1.0}}, Vec3::Zero(), SpringFamily::Tie, {500.0, 0.5},
                           m.rest_positions);
  tie.cluster = 0;
  m.springs.push_back(tie);
  m.families[static_cast<int>(SpringFamily::Tie)] = {500.0, 0.5};
  ASSERT_EQ(validate_model(m), "");
  nlohmann::json doc = model_to_json(m);
  ASSERT_TRUE(doc["families"].contains("tie"));
  doc["frames"] = doc["clusters"];
  doc.erase("clusters");
  doc["families"]["spoke"] = doc["families"]["tie"];
  doc["families"].erase("tie");
  doc["families"]["spoke"]["springs"]["frame"] = doc["families"]["spoke"]["springs"]["cluster"];
  doc["families"]["spoke"]["springs"].erase("cluster");
  expect_same_model(m, model_from_json(doc, "old.json"));
  EXPECT_EQ(parse_family("spoke", "--family"), SpringFamily::Tie);
}

TEST(ModelIo, DocumentFollowsTheSchema) {
  const SpringModel m = odd_model(1);
  const nlohmann::json doc = model_to_json(m, {{"mesh", "sphere.vtp"}}, {{"springs", 7}});
  EXPECT_EQ(doc["format"], "medspring-model");
  EXPECT_EQ(doc["version"], 1);
  EXPECT_EQ(doc["units"], "SI");
  EXPECT_EQ(doc["points"]["count"], m.num_points());
  EXPECT_EQ(doc["points"]["surface_points"], m.surface_points);
  EXPECT_EQ(doc["surface_faces"].size(), m.surface_faces.size());
  EXPECT_EQ(doc["families"]["angular"]["stiffness"], 20.0);
  EXPECT_EQ(doc["families"]["structural"]["springs"]["points"].size(),
            static_cast<size_t>(m.count(SpringFamily::Structural)));
  // Families without springs are left out.
  EXPECT_FALSE(doc["families"].contains("tie"));
  EXPECT_EQ(doc["provenance"]["mesh"], "sphere.vtp");
  EXPECT_EQ(doc["report"]["springs"], 7);
}

TEST(ModelIo, IsotropicDamperModeRoundTrips) {
  SpringModel m = build_surface_model(make_icosphere(1, 30.0));
  m.damper_mode = DamperMode::Isotropic;
  const nlohmann::json doc = model_to_json(m);
  EXPECT_EQ(doc["damper_mode"], "isotropic");
  EXPECT_EQ(model_from_json(doc, "m").damper_mode, DamperMode::Isotropic);
}

TEST(ModelIo, ScaledFamiliesRoundTrip) {
  // Shares that are not simple fractions (after scaling) come back within rounding.
  SpringModel m = odd_model(1);
  scale_family(m, SpringFamily::Angular, 1.37);
  set_family_parameters(m, SpringFamily::Return, {3.3, 0.07});
  expect_same_model(m, model_from_json(model_to_json(m), "m"));
}

TEST(ModelIo, FileRoundTripLeavesNoTemporaries) {
  TempDir dir("model-io");
  const SpringModel m = odd_model();
  const std::string path = (dir / "model.json").string();
  write_model(path, m, {{"mesh", "kidney.vtp"}, {"level", 2}});
  nlohmann::json prov;
  const SpringModel back = read_model(path, &prov);
  expect_same_model(m, back);
  EXPECT_EQ(prov["mesh"], "kidney.vtp");
  EXPECT_EQ(prov["level"], 2);
  // Overwriting goes through a temporary too, and replaces the file whole.
  SpringModel m2 = m;
  scale_family(m2, SpringFamily::Structural, 2.0);
  write_model(path, m2);
  expect_same_model(m2, read_model(path));
  std::vector<std::string> names;
  for (const auto& e : std::filesystem::directory_iterator(dir.path()))
    names.push_back(e.path().filename().string());
  EXPECT_EQ(names, std::vector<std::string>{"model.json"});
}

TEST(ModelIo, ReadBackModelStepsLikeTheOriginal) {
  // A model read from its file must simulate bit for bit like the one in memory (a run is
  // reproducible from model.json): the same forces at the same state, which needs the springs
  // back in their order, not regrouped by family name.
  const SpringModel m = odd_model();
  const SpringModel back = model_from_json(model_to_json(m), "m");
  ASSERT_EQ(m.springs.size(), back.springs.size());
  Eigen::VectorXd x = m.rest_positions, v = Eigen::VectorXd::Zero(x.size());
  for (int i = 0; i < x.size(); ++i) {
    x[i] += 1e-3 * std::sin(0.7 * i);  // a deformed, moving state
    v[i] = 0.01 * std::cos(1.3 * i);
  }
  Eigen::VectorXd fa = Eigen::VectorXd::Zero(x.size()), fb = fa;
  add_elastic_forces(m, x, fa);
  add_damping_forces(m, x, v, fa);
  add_elastic_forces(back, x, fb);
  add_damping_forces(back, x, v, fb);
  EXPECT_EQ((fa - fb).cwiseAbs().maxCoeff(), 0.0);
  int moved = 0;
  for (size_t k = 0; k < m.springs.size(); ++k)
    if (m.springs[k].family != back.springs[k].family ||
        m.springs[k].points != back.springs[k].points)
      ++moved;
  EXPECT_EQ(moved, 0) << "springs came back in another order";
}

TEST(SpringModel, SetFamilyParametersKeepsEachSpringsShare) {
  SpringModel m = build_surface_model(make_icosphere(2, 30.0));
  const SpringModel before = m;
  set_family_parameters(m, SpringFamily::Angular, {40.0, 0.03});
  EXPECT_EQ(m.families[static_cast<int>(SpringFamily::Angular)].stiffness, 40.0);
  EXPECT_EQ(m.families[static_cast<int>(SpringFamily::Angular)].damping, 0.03);
  int half = 0, full = 0;
  for (size_t k = 0; k < m.springs.size(); ++k) {
    const Spring &s = m.springs[k], &s0 = before.springs[k];
    if (s.family != SpringFamily::Angular) {
      // Other families are untouched.
      EXPECT_EQ(s.stiffness, s0.stiffness);
      EXPECT_EQ(s.damping, s0.damping);
      continue;
    }
    // Twice the nominal stiffness, 3x the damping: each spring follows by its own share.
    EXPECT_NEAR(s.stiffness, 2.0 * s0.stiffness, 1e-12);
    EXPECT_NEAR(s.damping, 3.0 * s0.damping, 1e-15);
    if (std::abs(s0.stiffness - 10.0) < 1e-12) {
      ++half;
      EXPECT_NEAR(s.stiffness, 20.0, 1e-12);
    } else {
      ++full;
      EXPECT_NEAR(s.stiffness, 40.0, 1e-12);
    }
  }
  EXPECT_EQ(half, 12 * 5);  // the odd-valence vertices' springs
  EXPECT_EQ(full, 150 * 3);
}

TEST(SpringModel, SetFamilyParametersKeepsAnOddDamper) {
  SpringModel m = odd_model();
  const double k0 = family_springs(m, SpringFamily::Structural)[0].stiffness;
  const double c0 = family_springs(m, SpringFamily::Structural)[0].damping;
  set_family_parameters(m, SpringFamily::Structural, {20.0, 0.04});
  EXPECT_NEAR(family_springs(m, SpringFamily::Structural)[0].stiffness, 0.5 * k0, 1e-12);
  EXPECT_NEAR(family_springs(m, SpringFamily::Structural)[0].damping, 2.0 * c0, 1e-15);
}

TEST(SpringModel, ScaleFamilyMultipliesNominalAndSprings) {
  SpringModel m = build_surface_model(make_icosphere(2, 30.0));
  const SpringModel before = m;
  scale_family(m, SpringFamily::Structural, 2.5);
  EXPECT_DOUBLE_EQ(m.families[0].stiffness, 2.5 * 40.0);
  EXPECT_DOUBLE_EQ(m.families[0].damping, 2.5 * 0.02);
  EXPECT_EQ(m.families[1].stiffness, before.families[1].stiffness);
  for (size_t k = 0; k < m.springs.size(); ++k) {
    const double f = m.springs[k].family == SpringFamily::Structural ? 2.5 : 1.0;
    EXPECT_DOUBLE_EQ(m.springs[k].stiffness, f * before.springs[k].stiffness);
    EXPECT_DOUBLE_EQ(m.springs[k].damping, f * before.springs[k].damping);
  }
}

TEST(ModelIo, ParseFamilyNamesEveryFamily) {
  for (int f = 0; f < kSpringFamilies; ++f) {
    const SpringFamily fam = static_cast<SpringFamily>(f);
    EXPECT_EQ(parse_family(family_name(fam), "x"), fam);
  }
  expect_input_error([] { parse_family("tendon", "--family"); }, {"--family", "tendon"});
  expect_input_error([] { parse_family("Structural", "--family"); },
                     {"--family"});  // names are lower case
}

TEST(ModelIo, WrongFormatIsRefused) {
  nlohmann::json doc = small_doc();
  doc["format"] = "medspring-medial";
  expect_input_error([&] { model_from_json(doc, "kidney.json"); }, {"kidney.json", "format"});
  expect_input_error([&] { model_from_json(nlohmann::json::array(), "kidney.json"); },
                     {"kidney.json", "format"});
}

TEST(ModelIo, FormatOfTheWrongTypeIsAnInputError) {
  // "format": 1 is as malformed as a wrong name; it must not escape as a JSON library error.
  nlohmann::json doc = small_doc();
  doc["format"] = 1;
  expect_input_error([&] { model_from_json(doc, "kidney.json"); }, {"kidney.json"});
  doc = small_doc();
  doc["damper_mode"] = 3;
  expect_input_error([&] { model_from_json(doc, "kidney.json"); }, {"damper_mode"});
}

TEST(ModelIo, OtherVersionsAreRefused) {
  nlohmann::json doc = small_doc();
  doc["version"] = 2;
  expect_input_error([&] { model_from_json(doc, "m.json"); }, {"m.json", "version", "2"});
  doc.erase("version");
  expect_input_error([&] { model_from_json(doc, "m.json"); }, {"version"});
  doc["version"] = "1";
  expect_input_error([&] { model_from_json(doc, "m.json"); }, {"version"});
}

TEST(ModelIo, SpringPointOutOfRangeNamesTheSpring) {
  nlohmann::json doc = small_doc();
  const int n = doc["points"]["count"];
  doc["families"]["structural"]["springs"]["points"][3][1] = n + 5;
  expect_input_error([&] { model_from_json(doc, "m.json"); },
                     {"m.json", "families.structural.springs.points[3]", std::to_string(n + 5)});
  doc = small_doc();
  doc["families"]["angular"]["springs"]["points"][0][2] = -1;
  expect_input_error([&] { model_from_json(doc, "m.json"); },
                     {"families.angular.springs.points[0]"});
  doc = small_doc();
  doc["families"]["return"]["springs"]["points"][2] = nlohmann::json::array();
  expect_input_error([&] { model_from_json(doc, "m.json"); },
                     {"families.return.springs.points[2]"});
}

TEST(ModelIo, NegativeFamilyParametersAreRefused) {
  nlohmann::json doc = small_doc();
  doc["families"]["angular"]["stiffness"] = -20.0;
  expect_input_error([&] { model_from_json(doc, "m.json"); }, {"families.angular.stiffness"});
  doc = small_doc();
  doc["families"]["structural"]["damping"] = -0.1;
  expect_input_error([&] { model_from_json(doc, "m.json"); }, {"families.structural.damping"});
  doc = small_doc();
  doc["families"]["structural"]["stiffness"] = "stiff";
  expect_input_error([&] { model_from_json(doc, "m.json"); }, {"families.structural.stiffness"});
}

TEST(ModelIo, MismatchedArrayLengthsAreRefused) {
  nlohmann::json doc = small_doc();
  doc["points"]["mass"].erase(doc["points"]["mass"].size() - 1);
  expect_input_error([&] { model_from_json(doc, "m.json"); }, {"points.mass"});
  doc = small_doc();
  doc["points"]["point_damping"].push_back(0.1);
  expect_input_error([&] { model_from_json(doc, "m.json"); }, {"points.point_damping"});
  doc = small_doc();
  doc["points"]["count"] = 7;
  expect_input_error([&] { model_from_json(doc, "m.json"); }, {"points.count"});
  doc = small_doc();
  doc["families"]["structural"]["springs"]["rest"].erase(0);
  expect_input_error([&] { model_from_json(doc, "m.json"); }, {"families.structural.springs"});
  doc = small_doc();
  doc["families"]["return"]["springs"]["offset"].erase(0);
  expect_input_error([&] { model_from_json(doc, "m.json"); }, {"families.return.springs.offset"});
  doc = small_doc();
  doc["families"]["structural"]["springs"]["weights"][4] = {1.0};
  expect_input_error([&] { model_from_json(doc, "m.json"); },
                     {"families.structural.springs.points[4]"});
}

TEST(ModelIo, UnknownFamilyIsRefused) {
  nlohmann::json doc = small_doc();
  doc["families"]["tendon"] = doc["families"]["structural"];
  expect_input_error([&] { model_from_json(doc, "m.json"); }, {"families.tendon", "tendon"});
}

TEST(ModelIo, OtherBadFieldsAreNamed) {
  nlohmann::json doc = small_doc();
  doc["points"].erase("rest_positions");
  expect_input_error([&] { model_from_json(doc, "m.json"); }, {"rest_positions"});
  doc = small_doc();
  doc["points"]["rest_positions"][4] = {1.0, 2.0};
  expect_input_error([&] { model_from_json(doc, "m.json"); }, {"points.rest_positions[4]"});
  doc = small_doc();
  doc["points"]["mass"][2] = 0.0;  // caught by validation: a point needs mass
  expect_input_error([&] { model_from_json(doc, "m.json"); }, {"m.json", "point 2"});
  doc = small_doc();
  doc["points"]["surface_points"] = 1000;
  expect_input_error([&] { model_from_json(doc, "m.json"); }, {"points.surface_points"});
  doc = small_doc();
  doc["surface_faces"][6] = {0, 1, 99};
  expect_input_error([&] { model_from_json(doc, "m.json"); }, {"surface_faces[6]"});
  doc = small_doc();
  doc.erase("families");
  expect_input_error([&] { model_from_json(doc, "m.json"); }, {"families"});
  doc = small_doc();
  doc["damper_mode"] = "viscous";
  expect_input_error([&] { model_from_json(doc, "m.json"); }, {"damper_mode"});
}

TEST(ModelIo, NonJsonAndMissingFilesNameTheFile) {
  TempDir dir("model-io");
  const std::string bad = (dir / "broken.json").string();
  std::ofstream(bad) << "{\"format\": \"medspring-model\", \"version\": 1,";
  expect_input_error([&] { read_model(bad); }, {bad, "JSON"});
  const std::string missing = (dir / "absent.json").string();
  expect_input_error([&] { read_model(missing); }, {missing});
  // A folder is not a model file either.
  expect_input_error([&] { read_model(dir.path().string()); }, {dir.path().string()});
}

// Found by fuzz/fuzz_model: a number past a double's range made nlohmann's parser throw its
// out_of_range, not the InputError every reader promises.
TEST(ModelIo, NumberTooLargeForADoubleIsRefusedAsBadJson) {
  TempDir dir("model-io");
  const std::string huge = (dir / "huge.json").string();
  std::ofstream(huge)
      << R"({"format": "medspring-model", "version": 1, "points": {"rest_positions": [[1e400, 0, 0]]}})";
  expect_input_error([&] { read_model(huge); }, {huge, "not valid JSON", "1e400"});
}
