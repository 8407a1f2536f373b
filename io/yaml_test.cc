#include "nfp/io/yaml.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <string>
#include <vector>

#include "nfp/core/error.h"

namespace nfp::io {
namespace {

ErrorInfo ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.info();
  }
  ADD_FAILURE() << "no error";
  return {};
}

// Numbers written for people: the shortest text that reads back as the same
// double (the truth here is the round trip and the digit count, not a copy of
// std::to_chars's output).
TEST(YamlNumber, EmitterWritesTheShortestFormThatReadsBackExactly) {
  const std::vector<double> values{0.05, 0.025, 1e-5, 0.1 + 0.2, -3.0, 1.0 / 3.0, 6.02214076e23, 5e-324, 0.0};
  YAML::Emitter out;
  out << YAML::Flow << YAML::BeginSeq;
  for (double x : values) out << Shortest{x};
  out << YAML::EndSeq;
  const YAML::Node read = YAML::Load(out.c_str());
  ASSERT_EQ(read.size(), values.size());
  for (size_t i = 0; i < values.size(); ++i) {
    const std::string text = read[i].Scalar();
    EXPECT_EQ(read[i].as<double>(), values[i]) << text;  // exact, bit for bit
    // Shortest: one significant digit fewer would not read back.
    std::string digits;
    for (char c : text.substr(0, text.find('e'))) {
      if (c >= '0' && c <= '9') digits += c;
    }
    digits.erase(0, std::min(digits.find_first_not_of('0'), digits.size()));
    while (!digits.empty() && digits.back() == '0') digits.pop_back();
    if (digits.size() > 1) {
      char shorter[400];
      std::snprintf(shorter, sizeof shorter, "%.*g", static_cast<int>(digits.size()) - 1, values[i]);
      EXPECT_NE(std::stod(shorter), values[i]) << text << " is not the shortest form";
    }
  }
  EXPECT_EQ(read[0].Scalar(), "0.05");  // the case: not 0.050000000000000003
  EXPECT_EQ(read[3].Scalar(), "0.30000000000000004");
}

TEST(YamlMap, ReadsTypedValuesAndNestedMaps) {
  const YamlMap m = YamlMap::LoadString(
      "name: lamp\nsize: 0.5\ncount: 3\non: true\ncolour: [1, 0.5, 0.25]\n"
      "patch:\n  width: 2\nitems:\n  - {k: 1}\n  - {k: 2}\n",
      "scene.yaml");
  EXPECT_EQ(m.String("name"), "lamp");
  EXPECT_EQ(m.Number("size", 0.0, 1.0), 0.5);
  EXPECT_EQ(m.Integer("count"), 3);
  EXPECT_TRUE(m.Bool("on"));
  EXPECT_EQ(m.Vector3("colour"), Eigen::Vector3d(1, 0.5, 0.25));
  EXPECT_EQ(m.Map("patch").Number("width"), 2.0);
  const auto items = m.MapList("items");
  ASSERT_EQ(items.size(), 2u);
  EXPECT_EQ(items[1].Integer("k"), 2);
  EXPECT_EQ(items[0].Integer("k"), 1);
  EXPECT_EQ(m.Number("missing", 7.0, 0.0, 10.0), 7.0);
  EXPECT_NO_THROW(m.CheckAllKeysUsed());
}

TEST(YamlMap, ErrorsNameFileLineColumnAndField) {
  const YamlMap m = YamlMap::LoadString("a: 1\nb:\n  c: .nan\n  d: [1, 2]\n  e: x\n", "rig.yaml");
  ErrorInfo e = ErrorOf([&] { m.Map("b").Number("c"); });
  EXPECT_EQ(e.file, "rig.yaml");
  EXPECT_EQ(e.line, 3);
  EXPECT_EQ(e.column, 6);
  EXPECT_EQ(e.field, "b.c");
  EXPECT_EQ(e.rule, "must be finite");
  e = ErrorOf([&] { m.Map("b").Vector3("d"); });
  EXPECT_EQ(e.field, "b.d");
  e = ErrorOf([&] { m.Map("b").Number("e"); });
  EXPECT_EQ(e.rule, "must be a number");
  e = ErrorOf([&] { m.Number("a", 2.0, 3.0); });
  EXPECT_EQ(e.line, 1);
  e = ErrorOf([&] { m.Number("zzz"); });
  EXPECT_EQ(e.rule, "is required");
  EXPECT_EQ(e.field, "zzz");
}

TEST(YamlMap, UnknownKeysAreErrors) {
  const YamlMap m = YamlMap::LoadString("a: 1\nnested:\n  x: 1\n  typo: 2\n", "c.yaml");
  m.Number("a");
  m.Map("nested").Number("x");
  const ErrorInfo e = ErrorOf([&] { m.CheckAllKeysUsed(); });
  EXPECT_EQ(e.field, "nested.typo");
  EXPECT_EQ(e.line, 4);
  EXPECT_EQ(e.rule, "unknown key");
}

TEST(YamlMap, SyntaxErrorsAndHostileInput) {
  ErrorInfo e = ErrorOf([] { YamlMap::LoadString("a: [1, 2\nb: 3\n", "bad.yaml"); });
  EXPECT_EQ(e.file, "bad.yaml");
  EXPECT_GT(e.line, 0);
  e = ErrorOf([] { YamlMap::LoadString(std::string(100, '[') + std::string(100, ']'), "deep.yaml"); });
  EXPECT_NE(e.rule.find("nested deeper"), std::string::npos);
  e = ErrorOf([] { YamlMap::LoadString("- 1\n- 2\n", "list.yaml"); });
  EXPECT_EQ(e.rule, "the top level must be a mapping");
  e = ErrorOf([] { YamlMap::LoadFile("/nonexistent/x.yaml"); });
  EXPECT_EQ(e.file, "/nonexistent/x.yaml");
}

TEST(YamlMap, ChoiceListsTheChoices) {
  const YamlMap m = YamlMap::LoadString("kind: spehre\n", "s.yaml");
  const ErrorInfo e = ErrorOf([&] { m.Choice("kind", {"sphere", "box"}); });
  EXPECT_EQ(e.value, "spehre");
  EXPECT_EQ(e.rule, "must be one of: sphere, box");
}

// Found by fuzzing the pipeline configuration reader: a name with a stray
// byte reached nlohmann::json, which threw its own exception in the stage hash.
TEST(YamlMap, StringsMustBeUtf8) {
  const YamlMap m = YamlMap::LoadString("ok: \"caf\xc3\xa9 \xe2\x82\xac \xf0\x9f\x92\xa1\"\n"
                                        "bad: \"a\x98" "b\"\nlist: [x, \"\xc3\"]\n"
                                        "overlong: \"\xc0\xaf\"\nsurrogate: \"\xed\xa0\x80\"\n",
                                        "u.yaml");
  EXPECT_EQ(m.String("ok"), "caf\xc3\xa9 \xe2\x82\xac \xf0\x9f\x92\xa1");
  ErrorInfo e = ErrorOf([&] { m.String("bad"); });
  EXPECT_EQ(e.field, "bad");
  EXPECT_EQ(e.line, 2);
  EXPECT_EQ(e.rule, "must be valid UTF-8 text");
  e = ErrorOf([&] { m.Strings("list"); });
  EXPECT_EQ(e.field, "list[1]");
  EXPECT_EQ(ErrorOf([&] { m.String("overlong"); }).rule, "must be valid UTF-8 text");
  EXPECT_EQ(ErrorOf([&] { m.String("surrogate"); }).rule, "must be valid UTF-8 text");
}

// Found by fuzzing: yaml-cpp accepts lists and mappings as keys (converting
// one to a string threw YAML::BadConversion) and keeps duplicate keys, of
// which a lookup sees only the first.
TEST(YamlMap, KeysMustBeUniqueNames) {
  YamlMap m = YamlMap::LoadString("a: 1\n? [x, y]\n: 2\n", "k.yaml");
  m.Number("a");
  ErrorInfo e = ErrorOf([&] { m.CheckAllKeysUsed(); });
  EXPECT_EQ(e.line, 2);
  EXPECT_EQ(e.rule, "a key must be a plain name, not a list or mapping");
  m = YamlMap::LoadString("a: 1\nb:\n  c: 2\n  c: 3\n", "k.yaml");
  m.Number("a");
  m.Map("b").Number("c");
  e = ErrorOf([&] { m.CheckAllKeysUsed(); });
  EXPECT_EQ(e.field, "b.c");
  EXPECT_EQ(e.line, 4);
  EXPECT_EQ(e.rule, "duplicate key");
}

}  // namespace
}  // namespace nfp::io
