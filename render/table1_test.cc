#include "nfp/render/table1.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <string>

#include "nfp/codec/wlf.h"
#include "nfp/core/error.h"
#include "nfp/core/file_io.h"
#include "nfp/core/synthetic.h"

namespace nfp::render {
namespace {

namespace fs = std::filesystem;
using codec::Budget;
using codec::CompressedLightField;

// The transform is orthonormal and butterflies run in double, but samples and
// coefficients are float32: the measured RMS and equation 5 agree to float
// rounding of the data, relative to the data RMS.
constexpr double kParsevalRelative = 1e-5;
// The paper prints its fractions to two significant digits, sometimes rounded
// and sometimes truncated: the worst case is 26841 / 1048576 = 0.0256 printed
// as 0.025, 2.4 % off, relative.
constexpr double kPaperPrintedRelative = 0.03;
// "% Err." to two decimals, rounded or truncated: 205.42 / 342.57 = 0.5996
// printed 0.59, absolute.
constexpr double kPaperPrintedErr = 0.01;

// The numbers ComputeTable1Scene reports are those of an independent encode
// at the same budget (EncodeStats) and of a real decode.
TEST(Table1, RowsMatchEncodeStatsAndDecode) {
  const GridShape shape = MakeGridShape(8, 8, 8, 8);
  const LightField field = BaffledLampLightField(shape, 3);
  const Patch patch = BaffledLampPatch();
  const double shares[] = {1.0, 0.3, 0.05};
  Table1Options options;
  options.slice_repeats = 3;
  const Table1Scene scene = ComputeTable1Scene("tiny", field, patch, shares, options);

  codec::EncodeOptions encode;
  encode.colour = codec::ColourMode::kSeparate;
  encode.patch = patch;
  const CompressedLightField lossless = CompressedLightField::Encode(field, encode);
  EXPECT_EQ(scene.coefficients, 3 * shape.samples());
  EXPECT_EQ(scene.nonzero, lossless.stats().nonzero_coefficients);
  EXPECT_DOUBLE_EQ(scene.data_rms, lossless.stats().data_rms);
  EXPECT_NEAR(scene.data_rms, field.Rms(), kParsevalRelative * field.Rms());
  ASSERT_EQ(scene.rows.size(), 3u);
  for (size_t i = 0; i < 3; ++i) {
    const Table1Row& row = scene.rows[i];
    EXPECT_EQ(row.keep_share, shares[i]);
    encode.budget = i == 0 ? Budget::Lossless()
                           : Budget::KeepCount(std::llround(shares[i] * static_cast<double>(scene.nonzero)));
    const CompressedLightField c = CompressedLightField::Encode(field, encode);
    EXPECT_EQ(row.kept, c.stats().kept_coefficients) << i;
    EXPECT_DOUBLE_EQ(row.kept_fraction, static_cast<double>(row.kept) / static_cast<double>(scene.coefficients));
    EXPECT_DOUBLE_EQ(row.rms, RmsDifference(c.Decode(), field)) << i;
    EXPECT_DOUBLE_EQ(row.predicted_rms, c.stats().predicted_rms) << i;
    EXPECT_NEAR(row.rms, row.predicted_rms, kParsevalRelative * scene.data_rms) << i;
    EXPECT_DOUBLE_EQ(row.relative_rms, row.rms / scene.data_rms);
    EXPECT_EQ(row.wlf_bytes, codec::SerializeWlf(c).size());
    EXPECT_GT(row.slice_ms, 0.0);
  }
  EXPECT_EQ(scene.rows[0].kept, scene.nonzero);
  EXPECT_NEAR(scene.rows[0].rms, 0.0, kParsevalRelative * scene.data_rms);  // float rounding only
  // Fewer coefficients, more error.
  EXPECT_LT(scene.rows[2].kept, scene.rows[1].kept);
  EXPECT_GT(scene.rows[2].rms, scene.rows[1].rms);
  EXPECT_GT(scene.rows[1].rms, 0.0);

  const std::string md = FormatTable1Markdown(std::span<const Table1Scene>(&scene, 1), "nfp table1 --test",
                                              "2000-01-01 00:00 UTC", "a test machine");
  EXPECT_NE(md.find("`nfp table1 --test`"), std::string::npos);
  EXPECT_NE(md.find("| " + std::to_string(scene.rows[1].kept) + " |"), std::string::npos) << md;
  EXPECT_NE(FormatTable1Text(std::span<const Table1Scene>(&scene, 1)).find(std::to_string(scene.rows[2].kept)),
            std::string::npos);
}

TEST(Table1, BadSharesAreErrors) {
  const LightField field = BaffledLampLightField(MakeGridShape(4, 4, 4, 4), 1);
  const double zero[] = {0.0};
  const double over[] = {1.5};
  EXPECT_THROW(ComputeTable1Scene("x", field, BaffledLampPatch(), zero), Error);
  EXPECT_THROW(ComputeTable1Scene("x", field, BaffledLampPatch(), over), Error);
  Table1Options options;
  options.slice_repeats = 0;
  const double one[] = {1.0};
  EXPECT_THROW(ComputeTable1Scene("x", field, BaffledLampPatch(), one, options), Error);
}

// The paper's figures as typed agree with each other (a typo check): "% Size"
// is kept / 32^4, "% Err." is RMS / data RMS, and the shares are what the
// header says.
TEST(Table1, PaperDataIsConsistent) {
  ASSERT_EQ(PaperTable1().size(), 3u);
  for (const PaperTable1Scene& s : PaperTable1()) {
    EXPECT_EQ(s.initial_size, 1048576);
    for (const PaperTable1Row& r : s.rows) {
      EXPECT_NEAR(static_cast<double>(r.kept) / static_cast<double>(s.initial_size), r.size_fraction,
                  kPaperPrintedRelative * r.size_fraction)
          << s.scene << " " << r.kept;
      EXPECT_NEAR(r.rms / s.data_rms, r.relative_rms, kPaperPrintedErr) << s.scene << " " << r.kept;
    }
  }
  // One coefficient of the lossless count.
  const std::vector<double> lamp = PaperKeepShares(*FindPaperTable1Scene("lamp"));
  const double tolerance = 1.0 / 89476 * 2;
  EXPECT_NEAR(lamp[1], 0.3, tolerance);
  EXPECT_NEAR(lamp[2], 0.2, tolerance);
  EXPECT_NEAR(lamp[3], 0.1, tolerance);
  const std::vector<double> room = PaperKeepShares(*FindPaperTable1Scene("room"));
  EXPECT_NEAR(room[2], 0.05, 2.0 / 541234);
  EXPECT_EQ(FindPaperTable1Scene("kitchen"), nullptr);
}

TEST(Table1, TruthCacheReusesAndRebuilds) {
  const fs::path dir = fs::temp_directory_path() / ("nfp_table1_cache_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  const fs::path scene_file = fs::path(NFP_SCENES_DIR) / "spheres.yaml";
  const std::string text = ReadFile(scene_file, 1 << 20);
  const acquisition::Scene scene = acquisition::LoadScene(scene_file);
  const GridShape shape = MakeGridShape(4, 4, 4, 4);
  acquisition::TruthOptions truth;
  truth.first_samples = 2;
  truth.target_relative_noise = 0;  // cheapest: the cache is under test, not the truth
  truth.threads = 1;
  bool cached = true;
  double seconds = -1;
  const LightField first = CachedTrueLightField(scene, text, scene.patches[0], shape, truth, dir, &cached, &seconds);
  EXPECT_FALSE(cached);
  EXPECT_GT(seconds, 0.0);  // traced now: the tracer's wall time
  EXPECT_GT(first.Rms(), 0.0);
  // A cached entry reports the time recorded when it was made, not its own
  // (near zero) read time: overwrite the record with a time no run takes.
  int records = 0;
  for (const auto& entry : fs::directory_iterator(dir)) {
    if (entry.path().string().ends_with(".seconds")) {
      WriteFileAtomic(entry.path(), std::string("1234.5\n"));
      ++records;
    }
  }
  ASSERT_EQ(records, 1);
  const LightField second = CachedTrueLightField(scene, text, scene.patches[0], shape, truth, dir, &cached, &seconds);
  EXPECT_TRUE(cached);
  EXPECT_EQ(seconds, 1234.5);  // exact: parsed from the record's decimal text
  EXPECT_EQ(first.data(), second.data());
  // Another seed is another entry.
  truth.seed = 2;
  CachedTrueLightField(scene, text, scene.patches[0], shape, truth, dir, &cached);
  EXPECT_FALSE(cached);
  // A damaged entry is rebuilt, not trusted.
  truth.seed = 1;
  int entries = 0;
  for (const auto& entry : fs::directory_iterator(dir)) {
    if (entry.path().extension() != ".npy") continue;
    ++entries;
    WriteFileAtomic(entry.path(), std::string("not a numpy file"));
  }
  EXPECT_EQ(entries, 2);
  const LightField third = CachedTrueLightField(scene, text, scene.patches[0], shape, truth, dir, &cached);
  EXPECT_FALSE(cached);
  EXPECT_EQ(third.data(), first.data());
  fs::remove_all(dir);
}

// A new tracer revision is a new key (and so a new entry), as is any change
// of the inputs; the same inputs give the same key.
TEST(Table1, TruthCacheKeyCoversTracerRevision) {
  const fs::path scene_file = fs::path(NFP_SCENES_DIR) / "spheres.yaml";
  const std::string text = ReadFile(scene_file, 1 << 20);
  const acquisition::Scene scene = acquisition::LoadScene(scene_file);
  const GridShape shape = MakeGridShape(4, 4, 4, 4);
  const acquisition::TruthOptions truth;
  const std::string key = TruthCacheKey(text, scene.patches[0], shape, truth);
  EXPECT_EQ(key, TruthCacheKey(text, scene.patches[0], shape, truth, acquisition::kTracerRevision));
  EXPECT_NE(key, TruthCacheKey(text, scene.patches[0], shape, truth, acquisition::kTracerRevision + 1));
  EXPECT_NE(key, TruthCacheKey(text, scene.patches[0], shape, truth, acquisition::kTracerRevision - 1));
  acquisition::TruthOptions other = truth;
  other.tracer.next_event = !truth.tracer.next_event;
  EXPECT_NE(key, TruthCacheKey(text, scene.patches[0], shape, other));
  // The sampling is part of the key: a finer truth is a new entry.
  acquisition::TruthOptions finer = truth;
  finer.target_relative_noise = truth.target_relative_noise / 2;
  EXPECT_NE(key, TruthCacheKey(text, scene.patches[0], shape, finer));
  finer = truth;
  finer.max_samples = 2 * truth.max_samples;
  EXPECT_NE(key, TruthCacheKey(text, scene.patches[0], shape, finer));
  EXPECT_NE(key, TruthCacheKey(text + " ", scene.patches[0], shape, truth));
}

}  // namespace
}  // namespace nfp::render
