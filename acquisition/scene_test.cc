#include "nfp/acquisition/scene.h"

#include <gtest/gtest.h>

#include <fstream>
#include <iostream>
#include <iterator>
#include <sstream>
#include <string>
#include <vector>

#include "nfp/core/error.h"

namespace nfp::acquisition {
namespace {

// A minimal valid scene in block style, so every value has a known line and
// column. Lines are 1-based.
const std::vector<std::string> kTemplate = {
    "materials:",                 // 1
    "  - name: e",                // 2
    "    kind: emitter",          // 3
    "    luminance: [1, 1, 1]",   // 4
    "objects:",                   // 5
    "  - type: sphere",           // 6
    "    material: e",            // 7
    "    center: [0, 0, 1]",      // 8
    "    radius: 0.1",            // 9
    "patches:",                   // 10
    "  - {name: p, origin: [0, 0, 0], tangent: [1, 0, 0], normal: [0, 0, 1], width: 1, height: 1}",  // 11
};

std::string TemplateWith(int line, const std::string& replacement) {
  std::ostringstream out;
  for (size_t i = 0; i < kTemplate.size(); ++i) {
    out << (static_cast<int>(i) + 1 == line ? replacement : kTemplate[i]) << "\n";
  }
  return out.str();
}

TEST(Scene, TemplateParses) {
  const Scene scene = ParseScene(TemplateWith(0, ""), "good.yaml");
  ASSERT_EQ(scene.objects.size(), 1u);
  EXPECT_EQ(scene.objects[0].shape, ShapeKind::kSphere);
  EXPECT_DOUBLE_EQ(scene.objects[0].radius_m, 0.1);
  ASSERT_EQ(scene.patches.size(), 1u);
  EXPECT_EQ(scene.patches[0].name, "p");
}

struct BadCase {
  std::string name;
  int line;                 // line of kTemplate replaced
  std::string replacement;
  int error_line;
  int error_column;
  std::string rule_part;    // a piece of the rule text
};

class BadScene : public ::testing::TestWithParam<BadCase> {};

TEST_P(BadScene, NamesFileLineAndColumn) {
  const BadCase& c = GetParam();
  try {
    ParseScene(TemplateWith(c.line, c.replacement), "bad.yaml");
    FAIL() << "no error for " << c.name;
  } catch (const Error& e) {
    EXPECT_EQ(e.info().file, "bad.yaml");
    EXPECT_EQ(e.info().line, c.error_line) << e.what();
    EXPECT_EQ(e.info().column, c.error_column) << e.what();
    EXPECT_NE(std::string(e.what()).find(c.rule_part), std::string::npos) << e.what();
  }
}

INSTANTIATE_TEST_SUITE_P(
    Scene, BadScene,
    ::testing::Values(BadCase{"UnknownKey", 9, "    radius: 0.1\n    colour: red", 10, 5, "unknown key"},
                      BadCase{"NaNRadius", 9, "    radius: .nan", 9, 13, "finite"},
                      BadCase{"InfCenter", 8, "    center: [0, .inf, 1]", 8, 17, "finite"},
                      BadCase{"NegativeRadius", 9, "    radius: -0.1", 9, 13, "positive"},
                      BadCase{"WrongType", 9, "    radius: big", 9, 13, "number"},
                      BadCase{"UnknownMaterial", 7, "    material: glass", 7, 15, "unknown material"},
                      BadCase{"UnknownShape", 6, "  - type: torus", 6, 11, "one of"},
                      BadCase{"NegativeLuminance", 4, "    luminance: [1, -1, 1]", 4, 16, "channel"},
                      BadCase{"AlbedoOnEmitter", 4, "    luminance: [1, 1, 1]\n    albedo: [1, 1, 1]", 5, 5,
                              "unknown key"}),
    [](const ::testing::TestParamInfo<BadCase>& param_info) { return param_info.param.name; });

TEST(Scene, GeneratorsExpand) {
  const std::string text = R"(
materials:
  - {name: e, kind: emitter, luminance: [1, 1, 1], profile: cosine, exponent: 2}
  - {name: m, kind: mirror, reflectance: [0.9, 0.9, 0.9]}
objects:
  - {type: disk, material: e, center: [0, 0, 1], normal: [0, 0, -1], radius: 0.1}
  - {type: louvers, name: l, material: m, count: 5, first_center: [0, 0, 0], step: [0.1, 0, 0], size: [0.001, 0.2, 0.03]}
  - {type: baffles, name: b, material: m, count: 3, first_center: [0, 0, 0], step: [0, 0.1, 0],
     normal: [0, 1, 0], tangent: [1, 0, 0], size: [0.5, 0.03]}
patches:
  - {name: p, origin: [0, 0, 0], tangent: [1, 0, 0], normal: [0, 0, -1], width: 1, height: 1}
)";
  const Scene scene = ParseScene(text, "gen.yaml");
  ASSERT_EQ(scene.objects.size(), 1u + 5u + 3u);
  EXPECT_EQ(scene.objects[5].shape, ShapeKind::kBox);
  EXPECT_NEAR(scene.objects[5].center_m.x(), 0.4, 1e-15);
  EXPECT_EQ(scene.objects[5].name, "l[4]");
  EXPECT_EQ(scene.objects[8].shape, ShapeKind::kRectangle);
  EXPECT_NEAR(scene.objects[8].center_m.y(), 0.2, 1e-15);
  // The baffle's local z is its normal.
  EXPECT_NEAR((scene.objects[8].world_from_local.col(2) - Eigen::Vector3d::UnitY()).norm(), 0.0, 1e-15);
  EXPECT_DOUBLE_EQ(scene.materials[0].ProfileFactor(0.5), 0.25);
}

TEST(Scene, TabulatedProfileInterpolates) {
  Material m;
  m.kind = MaterialKind::kEmitter;
  m.profile = EmissionProfile::kTable;
  m.table_theta_deg = {0, 60, 90};
  m.table_factor = {1.0, 0.5, 0.0};
  EXPECT_DOUBLE_EQ(m.ProfileFactor(1.0), 1.0);
  EXPECT_NEAR(m.ProfileFactor(std::cos(30.0 * M_PI / 180.0)), 0.75, 1e-12);
  EXPECT_NEAR(m.ProfileFactor(0.5), 0.5, 1e-12);
  EXPECT_EQ(m.ProfileFactor(-0.1), 0.0);
}

TEST(Scene, ShippedScenesLoad) {
  for (const char* name : {"spheres", "lamp", "room"}) {
    SCOPED_TRACE(name);
    const Scene scene = LoadScene(std::string(NFP_SCENES_DIR) + "/" + name + ".yaml");
    EXPECT_FALSE(scene.objects.empty());
    ASSERT_EQ(scene.patches.size(), 1u);
  }
  const Scene lamp = LoadScene(std::string(NFP_SCENES_DIR) + "/lamp.yaml");
  EXPECT_EQ(lamp.objects.size(), 2u + 5u + 11u);
  const Patch& opening = lamp.FindPatch("opening");
  EXPECT_NEAR((opening.bitangent() + Eigen::Vector3d::UnitY()).norm(), 0.0, 1e-15);
  EXPECT_THROW(lamp.FindPatch("nope"), Error);
}

// The example in docs/scenes.md is a valid scene.
TEST(Scene, DocsExampleParses) {
  std::ifstream in(std::string(NFP_SCENES_DIR) + "/../../docs/scenes.md");
  ASSERT_TRUE(in) << "docs/scenes.md not found";
  const std::string doc((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const size_t begin = doc.find("```yaml\n");
  ASSERT_NE(begin, std::string::npos);
  const size_t end = doc.find("```", begin + 8);
  const Scene scene = ParseScene(doc.substr(begin + 8, end - begin - 8), "docs/scenes.md");
  EXPECT_EQ(scene.name, "panel");
  try {
    ParseScene(TemplateWith(9, "    radius: -0.1"), "lamp.yaml");
  } catch (const Error& e) {
    std::cout << "example error: " << e.what() << "\n";
  }
}

TEST(Scene, MissingFileIsAnError) { EXPECT_THROW(LoadScene("/nonexistent/scene.yaml"), Error); }

}  // namespace
}  // namespace nfp::acquisition
