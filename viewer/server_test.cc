// The viewer's server over real HTTP on the loopback interface: its frames
// are nfp::render's views byte for byte, at every level of detail; bad
// requests and paths get errors and the server goes on.
#include "nfp/viewer/server.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <thread>

#include "nfp/codec/slice.h"
#include "nfp/codec/wlf.h"
#include "nfp/core/error.h"
#include "nfp/core/file_io.h"
#include "nfp/core/synthetic.h"
#include "nfp/photometry/illuminance.h"
#include "nfp/photometry/intensity.h"
#include "nfp/render/render.h"
#include "nfp/viewer/frames.h"
#include "nfp/viewer/levels.h"

// Last: <resolv.h> (through httplib.h) defines `_res`, which breaks Eigen's headers after it.
#include <httplib.h>

namespace nfp::viewer {
namespace {

namespace fs = std::filesystem;

class Server : public testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("nfp_viewer_server_test_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    codec::EncodeOptions options;
    options.patch = BaffledLampPatch();
    options.budget = {codec::Budget::Kind::kRelativeRms, 0.02};
    field_ = codec::CompressedLightField::Encode(BaffledLampLightField(MakeGridShape(8, 8, 16, 16), 3), options);
    codec::WriteWlf(dir_ / "lamp.wlf", field_);
  }
  void TearDown() override {
    if (server_) {
      server_->Stop();
      serving_.join();
    }
    fs::remove_all(dir_);
  }
  // Starts a server on any free port for `files`; returns a client for it.
  httplib::Client Start(std::vector<fs::path> files, ViewerOptions options = {}) {
    options.port = 0;
    server_ = std::make_unique<ViewerServer>(std::move(files), options);
    port_ = server_->Bind();
    serving_ = std::thread([this] { server_->Serve(); });
    return httplib::Client("127.0.0.1", port_);
  }

  fs::path dir_;
  codec::CompressedLightField field_;
  std::unique_ptr<ViewerServer> server_;
  std::thread serving_;
  int port_ = 0;
};

std::string Vec3(const Eigen::Vector3d& x) {
  char s[100];
  std::snprintf(s, sizeof s, "%.17g,%.17g,%.17g", x.x(), x.y(), x.z());
  return s;
}

std::string Query(const CameraRequest& c) {
  const auto v = Vec3;
  return "from=" + v(c.from_m) + "&at=" + v(c.at_m) + "&up=" + v(c.up) + "&fov=" + std::to_string(c.fov_deg) +
         "&size=" + std::to_string(c.width_px) + "x" + std::to_string(c.height_px);
}

TEST_F(Server, FramesAreRenderViewsAtEachLevel) {
  httplib::Client client = Start({dir_ / "lamp.wlf"});
  CameraRequest camera;
  camera.from_m = BaffledLampPatch().PointAt(0.5, 0.5) + Eigen::Vector3d(0.3, 0.2, -1.0);
  camera.at_m = BaffledLampPatch().PointAt(0.5, 0.5);
  camera.up = BaffledLampPatch().bitangent();
  camera.width_px = 96;
  camera.height_px = 64;
  const render::LookAtCamera look = MakeCamera(camera);
  const int levels = field_.trees().front().levels().levels();
  for (int level = 0; level <= levels; ++level) {
    const auto res = client.Get("/api/frame?" + Query(camera) + "&level=" + std::to_string(level));
    ASSERT_TRUE(res);
    ASSERT_EQ(res->status, 200) << res->body;
    EXPECT_EQ(res->get_header_value("X-Nfp-Level"), std::to_string(level));
    const codec::CompressedLightField cut = TruncateToLevel(field_, level);
    const render::View expected = render::RenderLightFieldView(cut, look.intrinsics, look.camera_from_luminaire);
    EXPECT_EQ(res->body, ViewBytes(expected)) << "level " << level;
    if (level == levels) {
      // The full level is what `nfp render` computes from the file itself.
      const render::View direct = render::RenderLightFieldView(codec::ReadWlf(dir_ / "lamp.wlf"), look.intrinsics,
                                                               look.camera_from_luminaire);
      EXPECT_EQ(res->body, ViewBytes(direct));
    }
  }
}

// Frames as codes are render::ToneMap's (what `nfp render` writes to its
// PNG) at the automatic exposure the header gives, or false colour: black
// where no patch was seen.
TEST_F(Server, FramesAsCodesAreToneMapped) {
  httplib::Client client = Start({dir_ / "lamp.wlf"});
  CameraRequest camera;
  camera.from_m = BaffledLampPatch().PointAt(0.5, 0.5) + Eigen::Vector3d(0.2, -0.1, -1.0);
  camera.at_m = BaffledLampPatch().PointAt(0.5, 0.5);
  camera.up = BaffledLampPatch().bitangent();
  camera.width_px = 64;
  camera.height_px = 48;
  const render::LookAtCamera look = MakeCamera(camera);
  const render::View view = render::RenderLightFieldView(field_, look.intrinsics, look.camera_from_luminaire);
  const auto srgb = client.Get("/api/frame?" + Query(camera) + "&codes=srgb&exposure=auto");
  ASSERT_TRUE(srgb);
  ASSERT_EQ(srgb->status, 200) << srgb->body;
  const double exposure = std::stod(srgb->get_header_value("X-Nfp-Auto-Exposure"));
  EXPECT_EQ(exposure, render::AutoExposure(view)) << "every digit";
  EXPECT_EQ(srgb->get_header_value("X-Nfp-Bytes-Per-Pixel"), "3");
  const render::Rgb8Image expected = render::ToneMap(view, exposure);
  EXPECT_EQ(srgb->body, std::string(expected.rgb.begin(), expected.rgb.end()));
  const auto false_colour = client.Get("/api/frame?" + Query(camera) + "&codes=false&exposure=0.01");
  ASSERT_TRUE(false_colour);
  ASSERT_EQ(false_colour->body.size(), 3 * view.coverage.size());
  int background = 0;
  for (size_t p = 0; p < view.coverage.size(); ++p) {
    if (view.coverage[p] > 0.0f) continue;
    ++background;
    EXPECT_EQ(false_colour->body.substr(3 * p, 3), std::string(3, '\0')) << p;
  }
  EXPECT_GT(background, 100) << "the view shows background";
  EXPECT_NE(false_colour->body, std::string(false_colour->body.size(), '\0'));
  EXPECT_EQ(client.Get("/api/frame?" + Query(camera) + "&codes=srgb")->status, 400) << "no exposure";
}

// Without room for decodes (--max-decode-mb 0) frames walk the tree: the
// same pixels as RenderView walking it, and the decoded frames' within float
// rounding.
TEST_F(Server, WithoutDecodesFramesWalkTheTree) {
  ViewerOptions options;
  options.max_decode_bytes = 0;
  httplib::Client client = Start({dir_ / "lamp.wlf"}, options);
  CameraRequest camera;
  camera.from_m = BaffledLampPatch().PointAt(0.5, 0.5) + Eigen::Vector3d(-0.2, 0.3, -1.0);
  camera.at_m = BaffledLampPatch().PointAt(0.5, 0.5);
  camera.up = BaffledLampPatch().bitangent();
  camera.width_px = 80;
  camera.height_px = 60;
  const render::LookAtCamera look = MakeCamera(camera);
  const auto res = client.Get("/api/frame?" + Query(camera));
  ASSERT_TRUE(res);
  ASSERT_EQ(res->status, 200) << res->body;
  render::RenderOptions walk;
  walk.max_decode_bytes = 0;
  const render::View walked = render::RenderLightFieldView(field_, look.intrinsics, look.camera_from_luminaire, walk);
  EXPECT_EQ(res->body, ViewBytes(walked));
  const render::View decoded = render::RenderLightFieldView(field_, look.intrinsics, look.camera_from_luminaire);
  ASSERT_TRUE(render::DecodePays(field_, int64_t{80} * 60, render::RenderOptions{}));
  const float top = *std::max_element(walked.radiance.data.begin(), walked.radiance.data.end());
  ASSERT_GT(top, 0.0f);
  // Float rounding of the decode's Haar steps against the walk's double sums:
  // a few float epsilons of the largest value (tree depth 4, 16 terms each).
  constexpr double kDecodeRelative = 1e-5;
  for (size_t i = 0; i < walked.radiance.data.size(); ++i)
    ASSERT_NEAR(walked.radiance.data[i], decoded.radiance.data[i], kDecodeRelative * top) << i;
}

TEST_F(Server, SeveralPatchesAreDrawnTogetherAndPickedApart) {
  // A second patch beside the first, as two openings of one luminaire.
  codec::EncodeOptions options;
  options.patch = BaffledLampPatch();
  options.patch.name = "second";
  options.patch.origin += Eigen::Vector3d(0.7, 0.0, 0.0);
  const codec::CompressedLightField second =
      codec::CompressedLightField::Encode(RandomLightField(MakeGridShape(4, 4, 8, 8), 3, 5), options);
  codec::WriteWlf(dir_ / "second.wlf", second);
  httplib::Client client = Start({dir_ / "lamp.wlf", dir_ / "second.wlf"});
  CameraRequest camera;
  camera.at_m = 0.5 * (BaffledLampPatch().PointAt(0.5, 0.5) + options.patch.PointAt(0.5, 0.5));
  camera.from_m = camera.at_m + 3.0 * BaffledLampPatch().normal;  // in front: light leaves along N
  camera.up = BaffledLampPatch().bitangent();
  camera.width_px = 128;
  camera.height_px = 64;
  const render::LookAtCamera look = MakeCamera(camera);
  const render::PatchField both[] = {{.patch = &field_.patch(), .compressed = &field_},
                                     {.patch = &second.patch(), .compressed = &second}};
  const auto frame = client.Get("/api/frame?" + Query(camera));
  ASSERT_TRUE(frame);
  ASSERT_EQ(frame->status, 200) << frame->body;
  EXPECT_EQ(frame->body, ViewBytes(render::RenderView(both, look.intrinsics, look.camera_from_luminaire)));
  // Each patch's centre, projected, picks that patch at (0.5, 0.5).
  for (int file = 0; file < 2; ++file) {
    const Eigen::Vector3d centre = (file == 0 ? field_.patch() : second.patch()).PointAt(0.5, 0.5);
    const Eigen::Vector2d px = look.intrinsics.Project(look.camera_from_luminaire * centre);
    const auto pick = client.Get("/api/pick?" + Query(camera) + "&x=" + std::to_string(px.x()) + "&y=" + std::to_string(px.y()));
    ASSERT_TRUE(pick);
    const auto json = nlohmann::json::parse(pick->body);
    ASSERT_TRUE(json["hit"]) << pick->body;
    EXPECT_EQ(json["file"], file);
    // std::to_string keeps 6 decimals of a pixel: a few micro-pixels on a patch 30+ px wide.
    constexpr double kPickTolerance = 1e-4;
    EXPECT_NEAR(json["u"].get<double>(), 0.5, kPickTolerance);
    EXPECT_NEAR(json["v"].get<double>(), 0.5, kPickTolerance);
  }
}

TEST_F(Server, SlicesAreTheCodecsSlices) {
  httplib::Client client = Start({dir_ / "lamp.wlf"});
  const auto angular = client.Get("/api/angular?file=0&u=0.3&v=0.6");
  ASSERT_TRUE(angular);
  ASSERT_EQ(angular->status, 200) << angular->body;
  EXPECT_EQ(angular->body, ImageBytes(codec::PositionalSlice(field_, 0.3, 0.6)));
  const auto spatial = client.Get("/api/spatial?file=0&kappa=0.5&lambda=0.45&level=2");
  ASSERT_TRUE(spatial);
  EXPECT_EQ(spatial->body, ImageBytes(codec::DirectionalSlice(field_, 0.5, 0.45, {.level = 2})));
}

// The far-field curves are photometry::FarFieldTable's C0, C90, C180 and
// C270 planes (nfp export's table), to the last bit through JSON.
TEST_F(Server, FarFieldIsThePhotometryLibrarysTable) {
  httplib::Client client = Start({dir_ / "lamp.wlf"});
  const auto res = client.Get("/api/farfield");
  ASSERT_TRUE(res);
  ASSERT_EQ(res->status, 200) << res->body;
  const auto json = nlohmann::json::parse(res->body);
  EXPECT_TRUE(json["available"].get<bool>());
  const codec::CompressedLightField* patches[] = {&field_};
  const std::string names[] = {"lamp.wlf"};
  const photometry::IntensityTable table =
      photometry::FarFieldTable(patches, names, photometry::AngleGrid{}, photometry::PhotometricFrame{});
  EXPECT_EQ(json["gamma_deg"].get<std::vector<double>>(), table.gamma_deg);
  int planes = 0;
  for (size_t c = 0; c < table.c_deg.size(); ++c) {
    const std::string key = std::to_string(static_cast<int>(table.c_deg[c]));
    if (table.c_deg[c] != 0 && table.c_deg[c] != 90 && table.c_deg[c] != 180 && table.c_deg[c] != 270) {
      EXPECT_FALSE(json["planes"].contains(key)) << key;
      continue;
    }
    ++planes;
    const std::vector<double> got = json["planes"][key].get<std::vector<double>>();
    ASSERT_EQ(got.size(), table.gamma_deg.size());
    for (size_t g = 0; g < got.size(); ++g) EXPECT_EQ(got[g], table.at(c, g)) << "C" << key << " gamma " << g;
  }
  EXPECT_EQ(planes, 4);
  EXPECT_EQ(json["max_candela"].get<double>(), table.MaxCandela());
  EXPECT_GT(table.MaxCandela(), 0.0);
  EXPECT_EQ(json["table_flux_lm"].get<double>(), photometry::TableFlux(table));
  EXPECT_EQ(client.Get("/api/farfield?c=5")->status, 400);
}

// Files in other units have no far field: the page is told why, with the
// photometry library's message naming the file and the field.
TEST_F(Server, NoFarFieldForFilesNotInCandelaPerSquareMetre) {
  codec::EncodeOptions options;
  options.patch = BaffledLampPatch();
  options.units = "W/(m^2 sr)";
  codec::WriteWlf(dir_ / "radiometric.wlf",
                  codec::CompressedLightField::Encode(RandomLightField(MakeGridShape(4, 4, 8, 8), 1, 3), options));
  httplib::Client client = Start({dir_ / "radiometric.wlf"});
  const auto res = client.Get("/api/farfield");
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 200);
  const auto json = nlohmann::json::parse(res->body);
  EXPECT_FALSE(json["available"].get<bool>());
  const std::string error = json["error"];
  EXPECT_NE(error.find("radiometric.wlf"), std::string::npos) << error;
  EXPECT_NE(error.find("units"), std::string::npos) << error;
  // The map says so too, as a bad request: the server goes on.
  EXPECT_EQ(client.Get("/api/illuminance?origin=0,0,-1&u=1,0,0&v=0,1,0&size=1x1&resolution=4x4")->status, 400);
  EXPECT_EQ(client.Get("/api/files")->status, 200);
}

// The illuminance map is photometry::NearFieldIlluminance's (nfp
// illuminance's), receiver by receiver, as float32.
TEST_F(Server, IlluminanceIsTheNearFieldMap) {
  httplib::Client client = Start({dir_ / "lamp.wlf"});
  photometry::ReceiverPlane plane;
  plane.origin = BaffledLampPatch().PointAt(0.5, 0.5) + Eigen::Vector3d(-1.0, -0.75, -1.2);
  plane.width_m = 2.0;
  plane.height_m = 1.5;
  plane.nx = 12;
  plane.ny = 9;
  const auto res =
      client.Get("/api/illuminance?origin=" + Vec3(plane.origin) + "&u=1,0,0&v=0,1,0&size=2x1.5&resolution=12x9");
  ASSERT_TRUE(res);
  ASSERT_EQ(res->status, 200) << res->body;
  EXPECT_EQ(res->get_header_value("X-Nfp-Width"), "12");
  EXPECT_EQ(res->get_header_value("X-Nfp-Height"), "9");
  const codec::CompressedLightField* patches[] = {&field_};
  const std::string names[] = {"lamp.wlf"};
  const std::vector<double> lux =
      photometry::NearFieldIlluminance(patches, names).At(plane.Points(), plane.normal());
  ASSERT_EQ(res->body.size(), lux.size() * sizeof(float));
  std::vector<float> got(lux.size());
  std::memcpy(got.data(), res->body.data(), res->body.size());
  double peak = 0.0;
  for (size_t i = 0; i < lux.size(); ++i) {
    EXPECT_EQ(got[i], static_cast<float>(lux[i])) << i;
    peak = std::max(peak, lux[i]);
  }
  EXPECT_GT(peak, 0.0) << "the receivers below the lamp are lit";
  EXPECT_NE(res->get_header_value("X-Nfp-Illuminance-Args").find("--size 2x1.5 --resolution 12x9"), std::string::npos);
  // Each bad value is named: {query, the parameter the error names}.
  const std::pair<const char*, const char*> bad[] = {
      {"origin=0,0,-1&u=1,0,0&v=0,1,0&size=1x1&resolution=1000x10", "resolution"},
      {"origin=0,0,-1&u=1,0,0.5&v=0,1,0&size=1x1&resolution=8x8", "u"},
      {"origin=0,0,-1&u=1,0,0&v=0,1,0&size=0x1&resolution=8x8", "size"},
      {"origin=0,0,-1&u=1,0,0&v=0,1,0&size=1x1", "resolution"}};
  for (const auto& [query, field] : bad) {
    const auto r = client.Get(std::string("/api/illuminance?") + query);
    ASSERT_TRUE(r);
    EXPECT_EQ(r->status, 400) << query;
    EXPECT_EQ(nlohmann::json::parse(r->body)["error"].get<std::string>().rfind(field, 0), 0u) << r->body;
  }
}

// The page's WebAssembly renderer reads the file with its sections stored
// uncompressed: the same field as the one on disk, a damaged file refused
// with its error, an index out of range named.
TEST_F(Server, WlfSendsTheFileUncompressed) {
  const std::string good = ReadFile(dir_ / "lamp.wlf", 1 << 30);
  WriteFileAtomic(dir_ / "cut.wlf", good.substr(0, good.size() - 10));
  httplib::Client client = Start({dir_ / "lamp.wlf", dir_ / "cut.wlf"});
  const auto res = client.Get("/api/wlf?file=0");
  ASSERT_TRUE(res);
  ASSERT_EQ(res->status, 200) << res->body;
  EXPECT_EQ(res->body, codec::SerializeWlf(field_, 0));
  EXPECT_EQ(res->get_header_value("X-Nfp-Path"), (dir_ / "lamp.wlf").string());
  const auto cut = client.Get("/api/wlf?file=1");
  EXPECT_EQ(cut->status, 400);
  EXPECT_NE(cut->body.find("cut.wlf"), std::string::npos) << cut->body;
  EXPECT_EQ(client.Get("/api/wlf?file=2")->status, 400);
  EXPECT_EQ(client.Get("/api/wlf")->status, 400);
  const nlohmann::json files = nlohmann::json::parse(client.Get("/api/files")->body);
  EXPECT_TRUE(files.contains("wasm"));
}

TEST_F(Server, FilesListsErrorsAndRereadsAChangedFile) {
  const std::string good = ReadFile(dir_ / "lamp.wlf", 1 << 30);
  WriteFileAtomic(dir_ / "cut.wlf", good.substr(0, good.size() - 10));
  httplib::Client client = Start({dir_ / "lamp.wlf", dir_ / "cut.wlf"});
  auto files = nlohmann::json::parse(client.Get("/api/files")->body);
  EXPECT_TRUE(files["files"][0]["ok"]);
  EXPECT_FALSE(files["files"][1]["ok"]);
  EXPECT_NE(files["files"][1]["error"].get<std::string>().find("cut.wlf"), std::string::npos);
  // A slice of the bad file: its error, status 400, and the server goes on.
  const auto bad = client.Get("/api/angular?file=1&u=0.5&v=0.5");
  EXPECT_EQ(bad->status, 400);
  // Repaired on disk: read again on the next listing.
  WriteFileAtomic(dir_ / "cut.wlf", good);
  files = nlohmann::json::parse(client.Get("/api/files")->body);
  EXPECT_TRUE(files["files"][1]["ok"]);
}

TEST_F(Server, OnlyItsRoutesAndOnlyItsHost) {
  httplib::Client client = Start({dir_ / "lamp.wlf"});
  EXPECT_EQ(client.Get("/")->status, 200);
  EXPECT_EQ(client.Get("/viewer.js")->status, 200);
  for (const char* path : {"/lamp.wlf", "/../lamp.wlf", "/etc/passwd", "/api/frame/../../etc/passwd"}) {
    const auto res = client.Get(path);
    ASSERT_TRUE(res) << path;
    EXPECT_EQ(res->status, 404) << path;
  }
  const auto unknown = client.Get("/api/frame?from=0,0,1&at=0,0,0&up=0,1,0&fov=40&size=8x8&file=/etc/passwd");
  EXPECT_EQ(unknown->status, 400);
  EXPECT_NE(unknown->body.find("unknown parameter"), std::string::npos);
  const auto other_host = client.Get("/", {{"Host", "example.com"}});
  EXPECT_EQ(other_host->status, 403);
}

TEST_F(Server, APortInUseIsAnErrorNamingIt) {
  Start({dir_ / "lamp.wlf"});
  ViewerOptions options;
  options.port = port_;
  ViewerServer second({dir_ / "lamp.wlf"}, options);
  try {
    second.Bind();
    FAIL() << "bound a port in use";
  } catch (const Error& e) {
    EXPECT_EQ(e.info().field, "--port");
    EXPECT_NE(std::string(e.what()).find("in use"), std::string::npos);
  }
}

}  // namespace
}  // namespace nfp::viewer
