// The viewer's request parser: every parameter checked and named.
#include "nfp/viewer/request.h"

#include <gtest/gtest.h>

#include "nfp/core/error.h"

namespace nfp::viewer {
namespace {

Params FrameParams() {
  return {{"from", "0.1,0.2,-2"}, {"at", "0,0,0"}, {"up", "0,-1,0"}, {"fov", "40"}, {"size", "512x256"}};
}

// The field an nfp::Error names when `params` is parsed as a frame request.
std::string FrameErrorField(const Params& params) {
  try {
    ParseFrameRequest(params);
  } catch (const Error& e) {
    return e.info().field;
  }
  return "(accepted)";
}

TEST(Request, AFrameReadsAsNfpRenderWouldTakeIt) {
  Params params = FrameParams();
  params.insert({"level", "3"});
  params.insert({"interp", "nearest"});
  const FrameRequest r = ParseFrameRequest(params);
  EXPECT_EQ(r.camera.from_m, Eigen::Vector3d(0.1, 0.2, -2));
  EXPECT_EQ(r.camera.width_px, 512);
  EXPECT_EQ(r.camera.height_px, 256);
  EXPECT_EQ(r.level, 3);
  EXPECT_EQ(r.interpolation, codec::Interpolation::kNearest);
  EXPECT_EQ(ParseFrameRequest(FrameParams()).level, -1) << "full by default";
  EXPECT_FALSE(r.auto_exposure) << "not asked for";
  EXPECT_EQ(r.codes, FrameRequest::Codes::kFloat);
  Params codes = FrameParams();
  codes.insert({"codes", "false"});
  codes.insert({"exposure", "auto"});
  EXPECT_TRUE(ParseFrameRequest(codes).auto_exposure);
  EXPECT_EQ(ParseFrameRequest(codes).codes, FrameRequest::Codes::kFalseColour);
  codes.find("exposure")->second = "0.25";
  EXPECT_EQ(ParseFrameRequest(codes).exposure, 0.25);
  EXPECT_FALSE(ParseFrameRequest(codes).auto_exposure);
  for (const char* bad : {"0", "-1", "yes"}) {
    codes.find("exposure")->second = bad;
    EXPECT_EQ(FrameErrorField(codes), "exposure") << bad;
  }
  codes.erase("exposure");
  EXPECT_EQ(FrameErrorField(codes), "exposure") << "codes need an exposure";
  codes.insert({"exposure", "1"});
  codes.find("codes")->second = "png";
  EXPECT_EQ(FrameErrorField(codes), "codes");
}

TEST(Request, CameraArgsReadBackToTheSameDoubles) {
  CameraRequest camera;
  camera.from_m = {0.1 + 0.2, -1.0 / 3.0, 2.0124611797498106};
  camera.at_m = {1e-17, 0, -0.0};
  camera.up = {0, -1, 1e-9};
  camera.fov_deg = 100.0 / 3.0;
  const std::string args = CameraArgs(camera);
  // "--from X --at X --up X --fov-deg F --size WxH"
  auto word = [&](const std::string& flag) {
    const size_t at = args.find(flag + " ") + flag.size() + 1;
    return args.substr(at, args.find(' ', at) - at);
  };
  EXPECT_EQ(render::ParseVector3(word("--from"), "from"), camera.from_m);
  EXPECT_EQ(render::ParseVector3(word("--at"), "at"), camera.at_m);
  EXPECT_EQ(render::ParseVector3(word("--up"), "up"), camera.up);
  EXPECT_EQ(std::stod(word("--fov-deg")), camera.fov_deg);
  EXPECT_NE(args.find("--size 512x512"), std::string::npos);
}

TEST(Request, BadParametersAreNamed) {
  auto with = [](const std::string& key, const std::string& value) {
    Params p = FrameParams();
    p.erase(key);
    p.insert({key, value});
    return p;
  };
  auto without = [](const std::string& key) {
    Params p = FrameParams();
    p.erase(key);
    return p;
  };
  EXPECT_EQ(FrameErrorField(without("from")), "from");
  EXPECT_EQ(FrameErrorField(with("from", "1,2")), "from");
  EXPECT_EQ(FrameErrorField(with("at", "nan,0,0")), "at");
  EXPECT_EQ(FrameErrorField(with("fov", "1e999")), "fov");
  EXPECT_EQ(FrameErrorField(with("fov", "180")), "--fov-deg") << "render::MakeLookAtCamera's own check";
  EXPECT_EQ(FrameErrorField(with("size", "4096x16")), "size") << "above kMaxViewSide_px";
  EXPECT_EQ(FrameErrorField(with("level", "-1")), "level");
  EXPECT_EQ(FrameErrorField(with("level", "2.5")), "level");
  EXPECT_EQ(FrameErrorField(with("interp", "cubic")), "interp");
  EXPECT_EQ(FrameErrorField(with("path", "/etc/passwd")), "path") << "unknown";
  Params twice = FrameParams();
  twice.insert({"fov", "30"});
  EXPECT_EQ(FrameErrorField(twice), "fov");
  EXPECT_EQ(FrameErrorField(with("from", "0,0,0")), "--at") << "camera at its target";
}

TEST(Request, AFileIndexForTheWasmRenderer) {
  EXPECT_EQ(ParseFileRequest({{"file", "3"}}), 3);
  EXPECT_THROW(ParseFileRequest({}), Error);
  EXPECT_THROW(ParseFileRequest({{"file", "-1"}}), Error);
  EXPECT_THROW(ParseFileRequest({{"file", "x"}}), Error);
  EXPECT_THROW(ParseFileRequest({{"file", "0"}, {"file", "1"}}), Error);
  EXPECT_THROW(ParseFileRequest({{"file", "0"}, {"path", "/etc/passwd"}}), Error);
}

TEST(Request, SlicesAndPicks) {
  const SliceRequest s = ParseSliceRequest({{"file", "1"}, {"u", "0.25"}, {"v", "1"}}, "u", "v");
  EXPECT_EQ(s.file, 1);
  EXPECT_EQ(s.a, 0.25);
  EXPECT_EQ(s.b, 1.0);
  EXPECT_THROW(ParseSliceRequest({{"file", "0"}, {"u", "1.5"}, {"v", "0"}}, "u", "v"), Error);
  EXPECT_THROW(ParseSliceRequest({{"file", "-1"}, {"u", "0"}, {"v", "0"}}, "u", "v"), Error);
  EXPECT_THROW(ParseSliceRequest({{"file", "0"}, {"kappa", "0"}, {"v", "0"}}, "u", "v"), Error);
  Params pick = FrameParams();
  pick.insert({"x", "10.5"});
  pick.insert({"y", "3"});
  EXPECT_EQ(ParsePickRequest(pick).x_px, 10.5);
  pick.insert({"level", "2"});
  EXPECT_THROW(ParsePickRequest(pick), Error) << "a pick has no level";
}

// A receiver plane reads as `nfp illuminance` takes it, and its arguments
// read back to the same plane.
TEST(Request, AReceiverPlaneReadsAsNfpIlluminanceTakesIt) {
  const Params params = {{"origin", "-0.5,0.25,-1"}, {"u", "1,0,0"}, {"v", "0,1,0"},
                         {"size", "2x1.5"}, {"resolution", "64x32"}};
  const photometry::ReceiverPlane plane = ParseIlluminanceRequest(params).plane;
  EXPECT_EQ(plane.origin, Eigen::Vector3d(-0.5, 0.25, -1));
  EXPECT_EQ(plane.width_m, 2.0);
  EXPECT_EQ(plane.height_m, 1.5);
  EXPECT_EQ(plane.nx, 64);
  EXPECT_EQ(plane.ny, 32);
  EXPECT_EQ(IlluminanceArgs(plane), "--plane -0.5,0.25,-1,1,0,0,0,1,0 --size 2x1.5 --resolution 64x32");
  auto field_of = [&](const std::string& key, const std::string& value) {
    Params p = params;
    p.erase(key);
    if (!value.empty()) p.insert({key, value});
    try {
      ParseIlluminanceRequest(p);
    } catch (const Error& e) {
      return e.info().field;
    }
    return std::string("(accepted)");
  };
  EXPECT_EQ(field_of("resolution", "257x4"), "resolution");
  EXPECT_EQ(field_of("resolution", ""), "resolution");
  EXPECT_EQ(field_of("size", "2"), "size");
  EXPECT_EQ(field_of("size", "-1x1"), "size");
  EXPECT_EQ(field_of("v", "0,0.9,0"), "u") << "not unit";
  EXPECT_EQ(field_of("v", "1,0,0"), "u") << "not orthogonal";
  EXPECT_EQ(field_of("origin", "0,nan,0"), "origin");
  EXPECT_EQ(field_of("level", "2"), "level") << "unknown here";
}

}  // namespace
}  // namespace nfp::viewer
