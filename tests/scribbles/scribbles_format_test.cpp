// The scribble file, version 1: every valid form parses, every invalid one throws an
// InputError naming the source and the place, and writing round-trips.
#include <cmath>
#include <limits>
#include <random>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "polychrome/error.h"
#include "polychrome/scribbles/scribbles_format.h"
#include "test_support.h"

using namespace polychrome;

namespace {

std::string wrap(const std::string& strokes, const std::string& extra = "") {
  return R"({"format": "polychrome-scribbles", "version": 1, "strokes": )" + strokes + extra + "}";
}

std::string one_point(const std::string& point) { return wrap(R"([{"color": "#ff0000", "points": [)" + point + "]}]"); }

// Expects parse_scribbles(text, "in.json") to throw "in.json: <place>: ..." with `problem` in it.
void expect_error(const std::string& text, const std::string& place, const std::string& problem) {
  SCOPED_TRACE(text.substr(0, 200));
  try {
    parse_scribbles(text, "in.json");
    ADD_FAILURE() << "no error; expected " << place << ": " << problem;
  } catch (const InputError& e) {
    const std::string m = e.what();
    // "line L column C" places are checked up to "column".
    const bool at_column = place.size() >= 6 && place.compare(place.size() - 6, 6, "column") == 0;
    EXPECT_EQ(m.rfind("in.json: " + place + (at_column ? " " : ": "), 0), 0u) << m;
    EXPECT_NO_THROW((void)nlohmann::json(m).dump()) << "message is not valid UTF-8";
    EXPECT_NE(m.find(problem), std::string::npos) << m;
    EXPECT_EQ(m.find('\n'), std::string::npos) << m;
  }
}

}  // namespace

TEST(ScribbleFormat, ParsesEveryPointKind) {
  const std::string text = R"({
    "format": "polychrome-scribbles", "version": 1, "unknown_key": {"ignored": [1, 2]},
    "strokes": [
      {"color": "#FF8000", "points": [{"face": 3, "bary": [0.2, 0.3, 0.5]}, {"vertex": 7},
                                      {"position": [1.5, -2, 3e-3]}]},
      {"color": "#00aaBB", "points": [{"vertex": 0}]}
    ],
    "feature_lines": [{"points": [{"vertex": 1}, {"face": 0, "bary": [1, 0, 0]}]}, {"points": []}]
  })";
  Scribbles s = parse_scribbles(text);
  ASSERT_EQ(s.strokes.size(), 2u);
  EXPECT_EQ(s.strokes[0].color, "#ff8000");
  EXPECT_DOUBLE_EQ(s.strokes[0].rgb[0], 1.0);
  EXPECT_DOUBLE_EQ(s.strokes[0].rgb[1], 128 / 255.0);
  EXPECT_DOUBLE_EQ(s.strokes[0].rgb[2], 0.0);
  EXPECT_EQ(s.strokes[1].color, "#00aabb");
  EXPECT_DOUBLE_EQ(s.strokes[1].rgb[2], 187 / 255.0);
  ASSERT_EQ(s.strokes[0].points.size(), 3u);
  const auto& p = s.strokes[0].points;
  EXPECT_EQ(p[0].kind, ScribblePoint::Kind::Face);
  EXPECT_EQ(p[0].face, 3);
  EXPECT_EQ(p[0].bary, (std::array<double, 3>{0.2, 0.3, 0.5}));
  EXPECT_EQ(p[1].kind, ScribblePoint::Kind::Vertex);
  EXPECT_EQ(p[1].vertex, 7);
  EXPECT_EQ(p[2].kind, ScribblePoint::Kind::Position);
  EXPECT_EQ(p[2].position, Vec3(1.5, -2, 3e-3));
  ASSERT_EQ(s.feature_lines.size(), 2u);
  EXPECT_EQ(s.feature_lines[0].points.size(), 2u);
  EXPECT_EQ(s.feature_lines[0].points[1].kind, ScribblePoint::Kind::Face);
  EXPECT_TRUE(s.feature_lines[1].points.empty());
}

TEST(ScribbleFormat, AcceptsEdgeCases) {
  // No strokes, no feature lines, version written as 1.0, null feature lines, tiny bary noise.
  EXPECT_TRUE(parse_scribbles(wrap("[]")).strokes.empty());
  EXPECT_TRUE(parse_scribbles(R"({"format": "polychrome-scribbles", "version": 1.0, "strokes": []})").strokes.empty());
  EXPECT_TRUE(parse_scribbles(wrap("[]", R"(, "feature_lines": null)")).feature_lines.empty());
  Scribbles s = parse_scribbles(one_point(R"({"face": 0, "bary": [-5e-7, 0.5000004, 0.5]})"));
  EXPECT_EQ(s.strokes[0].points[0].bary[0], -5e-7);
  // Leading whitespace and the largest int id are fine.
  s = parse_scribbles("  \n" + one_point(R"({"vertex": 2147483647})"));
  EXPECT_EQ(s.strokes[0].points[0].vertex, 2147483647);
  // Ids may be written as integral floats.
  s = parse_scribbles(one_point(R"({"face": 4.0, "bary": [0, 0, 1]})"));
  EXPECT_EQ(s.strokes[0].points[0].face, 4);
}

TEST(ScribbleFormat, RejectsBadJson) {
  expect_error("", "line 1 column", "unexpected end of input");
  expect_error("{\"format\": \"polychrome-scribbles\",\n \"version\": 1,\n \"strokes\": [\n  {\"color\" \"#ff0000\"}]}",
               "line 4 column", "syntax error");
  expect_error(wrap("[]") + " trailing", "line 1 column", "syntax error");
  expect_error(wrap("[]", ", 'single': 1"), "line 1 column", "syntax error");
  // Number overflow is a JSON-level error, reported with its position.
  expect_error(one_point(R"({"face": 0, "bary": [1e999, 0, 0]})"), "line 1 column", "number overflow");
  expect_error(one_point(R"({"position": [0, -1e400, 0]})"), "line 1 column", "number overflow");
  // Invalid UTF-8 inside a string.
  expect_error(wrap(R"([{"color": "#ff0000", "points": [{"vertex": 1}], "name": ")" + std::string("\xff\xfe") + "\"}]"),
               "line 1 column", "");
  expect_error("[1, 2]", "top level", "expected a JSON object");
}

TEST(ScribbleFormat, RejectsDeepNestingWithoutRecursing) {
  const std::string deep(200000, '[');
  expect_error(deep, "line 1 column 65", "nested deeper than 64");
  std::string ok = wrap("[]", R"(, "x": )" + std::string(50, '[') + std::string(50, ']'));
  EXPECT_NO_THROW(parse_scribbles(ok));
  // Brackets inside strings do not count.
  ok = wrap("[]", R"(, "x": ")" + std::string(100, '[') + R"(\"")");
  EXPECT_NO_THROW(parse_scribbles(ok));
}

TEST(ScribbleFormat, RejectsWrongHeader) {
  expect_error(R"({"version": 1, "strokes": []})", "top level", "missing \"format\"");
  expect_error(R"({"format": "polychrome-scribble", "version": 1, "strokes": []})", "format",
               "expected \"polychrome-scribbles\"");
  expect_error(R"({"format": 1, "version": 1, "strokes": []})", "format", "expected \"polychrome-scribbles\"");
  expect_error(R"({"format": "polychrome-scribbles", "strokes": []})", "top level", "missing \"version\"");
  expect_error(R"({"format": "polychrome-scribbles", "version": 2, "strokes": []})", "version",
               "version 2 is newer than this polychrome reads (1)");
  expect_error(R"({"format": "polychrome-scribbles", "version": "1", "strokes": []})", "version", "expected an integer");
  expect_error(R"({"format": "polychrome-scribbles", "version": 1.5, "strokes": []})", "version", "not an integer");
  expect_error(R"({"format": "polychrome-scribbles", "version": 0, "strokes": []})", "version", "not valid");
  expect_error(R"({"format": "polychrome-scribbles", "version": 1})", "top level", "missing \"strokes\"");
  expect_error(R"({"format": "polychrome-scribbles", "version": 1, "strokes": {}})", "strokes", "expected an array");
  expect_error(wrap("[]", R"(, "feature_lines": 3)"), "feature_lines", "expected an array");
  expect_error(wrap("[]", R"(, "feature_lines": [{}])"), "feature_lines[0]", "missing \"points\"");
}

TEST(ScribbleFormat, RejectsBadColors) {
  for (const char* c : {"\"#ff000\"", "\"ff0000\"", "\"#gg0000\"", "\"#ff00000\"", "\"#ff 000\"", "\"red\"", "123",
                        "null", "\"\""})
    expect_error(wrap(std::string(R"([{"color": )") + c + R"(, "points": [{"vertex": 0}]}])"), "strokes[0].color",
                 "expected a color \"#rrggbb\"");
  expect_error(wrap(R"([{"points": [{"vertex": 0}]}])"), "strokes[0]", "missing \"color\"");
  expect_error(wrap(R"([7])"), "strokes[0]", "expected an object");
}

TEST(ScribbleFormat, RejectsBadPoints) {
  expect_error(wrap(R"([{"color": "#ff0000"}])"), "strokes[0]", "missing \"points\"");
  expect_error(wrap(R"([{"color": "#ff0000", "points": []}])"), "strokes[0].points", "no points");
  expect_error(wrap(R"([{"color": "#ff0000", "points": {"vertex": 1}}])"), "strokes[0].points", "expected an array");
  expect_error(one_point("5"), "strokes[0].points[0]", "expected an object");
  expect_error(one_point("{}"), "strokes[0].points[0]", "expected one of");
  expect_error(one_point(R"({"vertex": 1, "face": 2, "bary": [1, 0, 0]})"), "strokes[0].points[0]", "more than one");
  expect_error(one_point(R"({"vertex": 1, "bary": [1, 0, 0]})"), "strokes[0].points[0]", "only meaningful");
  // Face ids and barycentric coordinates.
  expect_error(one_point(R"({"face": 1})"), "strokes[0].points[0]", "missing \"bary\"");
  expect_error(one_point(R"({"face": -1, "bary": [1, 0, 0]})"), "strokes[0].points[0].face", "negative");
  expect_error(one_point(R"({"face": 1.5, "bary": [1, 0, 0]})"), "strokes[0].points[0].face", "not an integer");
  expect_error(one_point(R"({"face": 3000000000, "bary": [1, 0, 0]})"), "strokes[0].points[0].face", "out of range");
  expect_error(one_point(R"({"face": 1e300, "bary": [1, 0, 0]})"), "strokes[0].points[0].face", "out of range");
  expect_error(one_point(R"({"face": true, "bary": [1, 0, 0]})"), "strokes[0].points[0].face", "expected an integer");
  expect_error(one_point(R"({"face": 0, "bary": [-0.01, 0.51, 0.5]})"), "strokes[0].points[0].bary[0]", "negative");
  expect_error(one_point(R"({"face": 0, "bary": [0.25, 0.25, 0.25]})"), "strokes[0].points[0].bary", "sum to 0.75, not 1");
  expect_error(one_point(R"({"face": 0, "bary": [0.5, 0.5]})"), "strokes[0].points[0].bary", "expected 3 numbers");
  expect_error(one_point(R"({"face": 0, "bary": [0.5, "NaN", 0.5]})"), "strokes[0].points[0].bary[1]",
               "expected a number");
  expect_error(one_point(R"({"face": 0, "bary": [0.5, null, 0.5]})"), "strokes[0].points[0].bary[1]",
               "expected a number");
  expect_error(one_point(R"({"face": 0, "bary": 1})"), "strokes[0].points[0].bary", "expected an array");
  // Vertex ids.
  expect_error(one_point(R"({"vertex": -3})"), "strokes[0].points[0].vertex", "negative");
  expect_error(one_point(R"({"vertex": "3"})"), "strokes[0].points[0].vertex", "expected an integer");
  expect_error(one_point(R"({"vertex": 18446744073709551615})"), "strokes[0].points[0].vertex", "out of range");
  // Positions: NaN (no JSON literal: a string), huge, wrong length.
  expect_error(one_point(R"({"position": [0, "NaN", 0]})"), "strokes[0].points[0].position[1]", "expected a number");
  expect_error(one_point(R"({"position": [0, 0, 1e300]})"), "strokes[0].points[0].position[2]", "not finite or beyond");
  expect_error(one_point(R"({"position": [0, 0, 0, 0]})"), "strokes[0].points[0].position", "expected 3 numbers");
  expect_error(one_point(R"({"position": "here"})"), "strokes[0].points[0].position", "expected an array");
}

TEST(ScribbleFormat, ErrorNamesTheStrokeAndPoint) {
  std::string strokes = "[";
  for (int i = 0; i < 4; ++i) {
    strokes += std::string(i ? "," : "") + R"({"color": "#123456", "points": [)";
    for (int j = 0; j < 8; ++j) {
      const bool bad = i == 3 && j == 7;
      strokes += std::string(j ? "," : "") + (bad ? R"({"face": 2, "bary": [0.5, 0.75, 0]})" : R"({"vertex": 1})");
    }
    strokes += "]}";
  }
  strokes += "]";
  expect_error(wrap(strokes), "strokes[3].points[7].bary", "sum to 1.25");
  expect_error(wrap("[]", R"(, "feature_lines": [{"points": [{"vertex": 0}, {"vertex": -1}]}])"),
               "feature_lines[0].points[1].vertex", "negative");
}

TEST(ScribbleFormat, RoundTripsExactly) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-1e3, 1e3), w(0, 1);
  Scribbles s;
  for (int i = 0; i < 5; ++i) {
    Stroke st;
    st.color = i % 2 ? "#a0b1c2" : "#00ff7f";
    for (int j = 0; j < 20; ++j) {
      ScribblePoint p;
      switch (j % 3) {
        case 0: {
          p.kind = ScribblePoint::Kind::Face;
          p.face = j * 1000 + i;
          const double a = w(rng), b = (1 - a) * w(rng);
          p.bary = {a, b, 1 - a - b};
          break;
        }
        case 1:
          p.kind = ScribblePoint::Kind::Vertex;
          p.vertex = 2147483647 - j;
          break;
        default:
          p.kind = ScribblePoint::Kind::Position;
          p.position = Vec3(u(rng), 1.0 / 3.0, j == 2 ? 1e-300 : -123456.789e5);
      }
      st.points.push_back(p);
    }
    s.strokes.push_back(st);
  }
  s.feature_lines.push_back(FeatureLine{s.strokes[1].points});
  // A stroke made in code with only rgb set is written with that color.
  Stroke rgb_only;
  rgb_only.rgb = Vec3(1.0, 0.5, 0.0);
  rgb_only.points.push_back(s.strokes[0].points[0]);
  s.strokes.push_back(rgb_only);

  const std::string text = scribbles_to_json(s);
  const Scribbles r = parse_scribbles(text, "roundtrip");
  ASSERT_EQ(r.strokes.size(), s.strokes.size());
  EXPECT_EQ(r.strokes.back().color, "#ff8000");
  for (std::size_t i = 0; i + 1 < s.strokes.size(); ++i) {
    EXPECT_EQ(r.strokes[i].color, s.strokes[i].color);
    ASSERT_EQ(r.strokes[i].points.size(), s.strokes[i].points.size());
    for (std::size_t j = 0; j < s.strokes[i].points.size(); ++j) {
      const auto &a = s.strokes[i].points[j], &b = r.strokes[i].points[j];
      EXPECT_EQ(a.kind, b.kind);
      EXPECT_EQ(a.face, b.face);
      EXPECT_EQ(a.vertex, b.vertex);
      EXPECT_EQ(a.bary, b.bary);  // bit-exact: the writer prints round-trip digits
      EXPECT_EQ(a.position, b.position);
    }
  }
  ASSERT_EQ(r.feature_lines.size(), 1u);
  EXPECT_EQ(r.feature_lines[0].points.size(), s.strokes[1].points.size());
  EXPECT_EQ(r.feature_lines[0].points[2].position, s.strokes[1].points[2].position);
  // Writing again gives the same text.
  EXPECT_EQ(scribbles_to_json(r), text);
  // Empty scribbles round-trip too.
  EXPECT_TRUE(parse_scribbles(scribbles_to_json(Scribbles{})).strokes.empty());
}

TEST(ScribbleFormat, ReadsFilesAndNamesMissingOnes) {
  const std::string dir = test::temp_dir();
  const std::string path = dir + "/s.json";
  test::write_text(path, one_point(R"({"vertex": 4})"));
  EXPECT_EQ(read_scribbles(path).strokes[0].points[0].vertex, 4);
  test::write_text(path, one_point(R"({"vertex": -4})"));
  try {
    read_scribbles(path);
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()).rfind(path + ": strokes[0].points[0].vertex: ", 0), 0u) << e.what();
  }
  try {
    read_scribbles(dir + "/missing.json");
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()).rfind(dir + "/missing.json: cannot read: ", 0), 0u) << e.what();
  }
}

TEST(ScribbleFormat, ValidateChecksIdsAgainstTheMesh) {
  Mesh m = test::strip(5);  // 12 vertices, 10 triangle faces
  ASSERT_EQ(m.num_faces(), 10);
  Scribbles s = parse_scribbles(wrap(R"([{"color": "#ff0000", "points": [{"vertex": 11}, {"face": 9, "bary": [1, 0, 0]}]},
      {"color": "#00ff00", "points": [{"vertex": 0}, {"position": [0, 0, 0]}, {"face": 10, "bary": [1, 0, 0]}]}])"));
  try {
    validate_scribbles(s, m, "s.json");
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "s.json: strokes[1].points[2]: face 10 is out of range (the mesh has 10 faces)");
  }
  s.strokes[1].points[2].face = 9;
  EXPECT_NO_THROW(validate_scribbles(s, m, "s.json"));
  s.strokes[0].points[0].vertex = 12;
  try {
    validate_scribbles(s, m, "s.json");
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_STREQ(e.what(), "s.json: strokes[0].points[0]: vertex 12 is out of range (the mesh has 12 vertices)");
  }
  s.strokes[0].points[0].vertex = 1;
  s.feature_lines.push_back(FeatureLine{{s.strokes[0].points[0]}});
  s.feature_lines[0].points[0].vertex = 99;
  EXPECT_THROW(validate_scribbles(s, m, "s.json"), InputError);
  // Points made in code are checked for finiteness too.
  s.feature_lines.clear();
  s.strokes[1].points[1].position[0] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(validate_scribbles(s, m, "s.json"), InputError);
}
