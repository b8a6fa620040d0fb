#include "hjarl/common/config.hpp"

#include <cmath>
#include <fstream>
#include <functional>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

namespace hjarl::config {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;
using ::testing::StartsWith;

// Message of the ConfigError thrown by f (fails the test if nothing or something else is thrown).
std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const ConfigError& e) {
    return e.what();
  }
  ADD_FAILURE() << "expected a ConfigError";
  return {};
}

TEST(Config, ReadsEveryScalarType) {
  auto doc = load_string(R"(
flag: true
off: False
count: -42
big: 9000000000
seed: 18446744073709551615
plus: +7
rate: 2.5e-3
whole: 3
name: weno5
quoted: "hello: world"
number_as_string: 1.0
)");
  Node r = doc.root();
  EXPECT_TRUE(r.get<bool>("flag"));
  EXPECT_FALSE(r.get<bool>("off"));
  EXPECT_EQ(r.get<int>("count"), -42);
  EXPECT_EQ(r.get<std::int64_t>("big"), 9000000000LL);
  EXPECT_EQ(r.get<std::uint64_t>("seed"), 18446744073709551615ULL);
  EXPECT_EQ(r.get<int>("plus"), 7);
  EXPECT_DOUBLE_EQ(r.get<double>("rate"), 2.5e-3);
  EXPECT_DOUBLE_EQ(r.get<double>("whole"), 3.0);
  EXPECT_EQ(r.get<std::string>("name"), "weno5");
  EXPECT_EQ(r.get<std::string>("quoted"), "hello: world");
  EXPECT_EQ(r.get<std::string>("number_as_string"), "1.0");
  EXPECT_NO_THROW(doc.check_all_used());
}

TEST(Config, DefaultsApplyOnlyWhenAbsent) {
  Node r = load_string("cfl: 0.9\n").root();
  EXPECT_DOUBLE_EQ(r.get("cfl", 0.5), 0.9);
  EXPECT_DOUBLE_EQ(r.get("dt", 0.01), 0.01);
  EXPECT_EQ(r.get<std::string>("scheme", "weno5"), "weno5");
  EXPECT_EQ(r.get("steps", 10), 10);
  EXPECT_THAT(error_of([&] { r.get<int>("cfl", 1); }), HasSubstr("cfl: expected an integer, got \"0.9\""));
}

TEST(Config, ReadsSequences) {
  auto doc = load_string(R"(
grid: [64, 128]
lo: [-1.0, 0.5e1]
names:
  - a
  - b
mask: [true, false, true]
empty: []
nothing:
)");
  Node r = doc.root();
  EXPECT_EQ(r.get<std::vector<int>>("grid"), (std::vector<int>{64, 128}));
  EXPECT_EQ(r.get<std::vector<double>>("lo"), (std::vector<double>{-1.0, 5.0}));
  EXPECT_EQ(r.get<std::vector<std::string>>("names"), (std::vector<std::string>{"a", "b"}));
  EXPECT_EQ(r.get<std::vector<bool>>("mask"), (std::vector<bool>{true, false, true}));
  EXPECT_TRUE(r.get<std::vector<int>>("empty").empty());
  EXPECT_TRUE(r.get<std::vector<int>>("nothing").empty());  // null reads as an empty sequence
  EXPECT_EQ(r.at("grid").size(), 2u);
  EXPECT_EQ(r.get("missing", std::vector<int>{1, 2}), (std::vector<int>{1, 2}));
  EXPECT_THAT(error_of([&] { r.get<std::vector<int>>("lo"); }),
              HasSubstr("lo[0]: expected an integer, got \"-1.0\" (line 3)"));
  EXPECT_THAT(error_of([&] { r.get<int>("grid"); }),
              HasSubstr("grid: expected an integer, got a sequence"));
  EXPECT_NO_THROW(doc.check_all_used());
}

TEST(Config, ItemsAndChildren) {
  auto doc = load_string(R"(
agents:
  - name: a
    lr: 1e-3
  - name: b
    lr: 2e-3
solver:
  cfl: 0.5
)");
  Node r = doc.root();
  std::vector<Node> agents = r.at("agents").items();
  ASSERT_EQ(agents.size(), 2u);
  EXPECT_EQ(agents[1].path(), "agents[1]");
  EXPECT_EQ(agents[1].get<std::string>("name"), "b");
  EXPECT_DOUBLE_EQ(agents[0].get<double>("lr"), 1e-3);
  EXPECT_TRUE(r.has("solver"));
  EXPECT_FALSE(r.optional_child("logging").has_value());
  EXPECT_DOUBLE_EQ(r.optional_child("solver")->get<double>("cfl"), 0.5);
  EXPECT_THAT(error_of([&] { r.child("agents"); }), HasSubstr("agents: expected a map, got a sequence (line 2)"));
  EXPECT_THAT(error_of([&] { agents[0].items(); }), HasSubstr("agents[0]: expected a sequence, got a map"));
  // agents[0].name and agents[1].lr were never read.
  EXPECT_THAT(error_of([&] { doc.check_all_used(); }), HasSubstr("agents[0].name: unknown key"));
}

TEST(Config, MissingRequiredKey) {
  Node r = load_string("solver:\n  cfl: 0.5\n", "sig.yaml").root();
  EXPECT_THAT(error_of([&] { r.get<int>("steps"); }), AllOf(StartsWith("sig.yaml: steps: "), HasSubstr("missing required key")));
  EXPECT_THAT(error_of([&] { r.child("solver").get<double>("dt"); }),
              HasSubstr("sig.yaml: solver.dt: missing required key (line 1)"));
  EXPECT_THAT(error_of([&] { r.child("grid"); }), HasSubstr("grid: missing required key"));
}

TEST(Config, WrongTypes) {
  Node r = load_string(R"(
word: abc
frac: 1.5
neg: -5
quoted: "5"
yes_flag: yes
one: 1
map: {a: 1}
null_value:
)").root();
  EXPECT_THAT(error_of([&] { r.get<int>("word"); }), HasSubstr("word: expected an integer, got \"abc\" (line 2)"));
  EXPECT_THAT(error_of([&] { r.get<int>("frac"); }), HasSubstr("frac: expected an integer, got \"1.5\""));
  EXPECT_THAT(error_of([&] { r.get<std::uint64_t>("neg"); }),
              HasSubstr("neg: expected a non-negative integer, got \"-5\""));
  EXPECT_THAT(error_of([&] { r.get<int>("quoted"); }), HasSubstr("got \"5\" (a quoted string)"));
  EXPECT_THAT(error_of([&] { r.get<bool>("yes_flag"); }),
              HasSubstr("yes_flag: expected a boolean (true or false), got \"yes\""));
  EXPECT_THAT(error_of([&] { r.get<bool>("one"); }), HasSubstr("got \"1\""));
  EXPECT_THAT(error_of([&] { r.get<double>("word"); }), HasSubstr("word: expected a number, got \"abc\""));
  EXPECT_THAT(error_of([&] { r.get<std::string>("map"); }), HasSubstr("map: expected a string, got a map"));
  EXPECT_THAT(error_of([&] { r.get<std::string>("null_value"); }), HasSubstr("null_value: expected a string, got null"));
  EXPECT_THAT(error_of([&] { r.get<int>("null_value", 3); }), HasSubstr("expected an integer, got null"));
  EXPECT_THAT(error_of([&] { r.at("word").get<int>("x"); }), HasSubstr("word: expected a map, got \"abc\""));
}

TEST(Config, IntegerOverflowRejected) {
  Node r = load_string("huge: 99999999999999999999\nmid: 3000000000\nlow: -9223372036854775809\n").root();
  EXPECT_THAT(error_of([&] { r.get<std::int64_t>("huge"); }),
              HasSubstr("huge: integer out of range [-9223372036854775808, 9223372036854775807], got "
                        "\"99999999999999999999\""));
  EXPECT_THAT(error_of([&] { r.get<std::uint64_t>("huge"); }), HasSubstr("huge: integer out of range"));
  EXPECT_THAT(error_of([&] { r.get<int>("mid"); }), HasSubstr("mid: integer out of range [-2147483648, 2147483647]"));
  EXPECT_EQ(r.get<std::int64_t>("mid"), 3000000000LL);
  EXPECT_THAT(error_of([&] { r.get<std::int64_t>("low"); }), HasSubstr("low: integer out of range"));
}

TEST(Config, NonFiniteDoublesRejected) {
  Node r = load_string("a: .nan\nb: .inf\nc: -.Inf\nd: nan\ne: inf\nf: 1e999\n").root();
  for (const char* key : {"a", "b", "c", "d", "e"})
    EXPECT_THAT(error_of([&] { r.get<double>(key); }), HasSubstr(std::string(key) + ": expected a finite number"));
  EXPECT_THAT(error_of([&] { r.get<double>("f"); }), HasSubstr("f: number out of range, got \"1e999\""));
}

TEST(Config, EnumListsAllowedValues) {
  Node r = load_string("solver:\n  spatial_scheme: eno3\n  time: rk3\n", "configs/sig.yaml").root().child("solver");
  EXPECT_EQ(error_of([&] { r.get_enum("spatial_scheme", {"upwind1", "eno2", "weno5"}); }),
            "configs/sig.yaml: solver.spatial_scheme: expected one of [upwind1, eno2, weno5], got \"eno3\" (line 2)");
  EXPECT_EQ(r.get_enum("time", {"euler", "rk3"}), "rk3");
  EXPECT_EQ(r.get_enum("limiter", {"none", "minmod"}, "none"), "none");
}

TEST(Config, RangeHelpers) {
  Node r = load_string("cfl: 1.5\nsteps: 0\ndt: -0.1\nok: 0.25\n").root();
  EXPECT_THAT(error_of([&] { r.get_in_range("cfl", 0.0, 1.0); }), HasSubstr("cfl: expected a value in [0, 1], got 1.5"));
  EXPECT_THAT(error_of([&] { r.get_in_range("steps", 1, 100); }), HasSubstr("steps: expected a value in [1, 100], got 0"));
  EXPECT_THAT(error_of([&] { r.get_positive("dt"); }), HasSubstr("dt: expected a positive number, got -0.1"));
  EXPECT_THAT(error_of([&] { r.get_positive("steps"); }), HasSubstr("expected a positive number"));
  EXPECT_DOUBLE_EQ(r.get_in_range("ok", 0.0, 1.0), 0.25);
  EXPECT_DOUBLE_EQ(r.get_positive("ok"), 0.25);
  EXPECT_EQ(r.get_in_range<std::uint64_t>("absent", 1, 10, 4), 4u);
  EXPECT_DOUBLE_EQ(r.get_positive("absent", 2.0), 2.0);
}

TEST(Config, UnknownKeyWithSuggestion) {
  auto doc = load_string("solver:\n  cfl: 0.5\n  sptial_scheme: weno5\n  zzz: 1\n", "sig.yaml");
  Node solver = doc.root().child("solver");
  solver.get<double>("cfl");
  solver.get_enum("spatial_scheme", {"upwind1", "weno5"}, "weno5");
  EXPECT_EQ(error_of([&] { solver.finish(); }),
            "sig.yaml: solver.sptial_scheme: unknown key (did you mean \"spatial_scheme\"?) (line 3)");
  EXPECT_EQ(error_of([&] { doc.check_all_used(); }),
            "sig.yaml: solver.sptial_scheme: unknown key (did you mean \"spatial_scheme\"?) (line 3)");
  solver.has("sptial_scheme");  // now it counts as used; zzz has no close match
  EXPECT_THAT(error_of([&] { solver.finish(); }),
              HasSubstr("solver.zzz: unknown key (known keys: cfl, spatial_scheme, sptial_scheme) (line 4)"));
}

TEST(Config, CheckAllUsedFindsNestedUnusedKey) {
  auto doc = load_string(R"(
solver:
  cfl: 0.5
  grid:
    n: 64
    extra: 1
learner:
  lr: 1e-3
)");
  Node r = doc.root();
  Node solver = r.child("solver");
  solver.get<double>("cfl");
  EXPECT_EQ(solver.child("grid").get<int>("n"), 64);
  EXPECT_NO_THROW(solver.finish());  // finish() only looks at solver's own keys
  EXPECT_THAT(error_of([&] { doc.check_all_used(); }), HasSubstr("solver.grid.extra: unknown key (known keys: n) (line 6)"));
  solver.child("grid").get<int>("extra");
  EXPECT_THAT(error_of([&] { doc.check_all_used(); }), HasSubstr("learner: unknown key (known keys: solver) (line 7)"));
  EXPECT_EQ(r.keys(), (std::vector<std::string>{"solver", "learner"}));  // keys() marks all as used
  EXPECT_THAT(error_of([&] { doc.check_all_used(); }), HasSubstr("learner.lr: unknown key"));
}

TEST(Config, NestedPathsInMessages) {
  Node r = load_string(R"(a:
  b:
    - {c: 1}
    - {c: 2}
    - c: x
)").root();
  Node item = r.child("a").at("b").items()[2];
  EXPECT_THAT(error_of([&] { item.get<int>("c"); }), HasSubstr("<string>: a.b[2].c: expected an integer, got \"x\" (line 5)"));
  EXPECT_THAT(error_of([&] { item.fail("custom check failed"); }), HasSubstr("<string>: a.b[2]: custom check failed (line 5)"));
}

TEST(Config, EmptyDocumentAndNullSection) {
  auto doc = load_string("");
  EXPECT_FALSE(doc.root().has("x"));
  EXPECT_EQ(doc.root().get("x", 3), 3);
  auto doc2 = load_string("logging:\n# everything commented out\n");
  EXPECT_EQ(doc2.root().child("logging").get<std::string>("level", "info"), "info");
  EXPECT_NO_THROW(doc2.check_all_used());
}

TEST(Config, DuplicateKeysRejected) {
  EXPECT_THAT(error_of([] { load_string("a:\n  x: 1\n  x: 2\n"); }), HasSubstr("<string>: a.x: duplicate key (line 3)"));
}

TEST(Config, SyntaxErrorHasLineAndColumn) {
  EXPECT_THAT(error_of([] { load_string("a: [1, 2\nb: 3\n", "bad.yaml"); }),
              AllOf(StartsWith("bad.yaml: YAML syntax error: "), HasSubstr("(line 2, column")));
  EXPECT_THAT(error_of([] { load_string("a: 1\n\tb: 2\n"); }), HasSubstr("(line 2"));
}

TEST(Config, LoadFile) {
  EXPECT_THAT(error_of([] { load_file("/nonexistent/dir/sig.yaml"); }),
              AllOf(StartsWith("/nonexistent/dir/sig.yaml: cannot open file"), HasSubstr("No such file")));
  std::filesystem::path path = std::filesystem::temp_directory_path() / "hjarl_test_config.yaml";
  {
    std::ofstream out(path);
    out << "solver:\n  cfl: 0.5\n  steps: abc\n";
  }
  auto doc = load_file(path);
  EXPECT_EQ(doc.source(), path.string());
  EXPECT_DOUBLE_EQ(doc.root().child("solver").get<double>("cfl"), 0.5);
  EXPECT_THAT(error_of([&] { doc.root().child("solver").get<int>("steps"); }),
              HasSubstr(path.string() + ": solver.steps: expected an integer, got \"abc\" (line 3)"));
  std::filesystem::remove(path);
}

TEST(Config, SetOverridesNestedAndSequenceValues) {
  auto doc = load_string("solver:\n  cfl: 0.9\n  grid: [32, 32]\nagents:\n  - lr: 1\n  - lr: 2\nname: x\n");
  doc.set("solver.cfl", "0.5");
  doc.set("solver.grid", "[64, 128, 256]");
  doc.apply_override("agents[1].lr=7");
  doc.set("solver.grid[0]", "65");
  doc.set("learner.optim.lr", "3e-4");  // intermediate maps are created
  doc.apply_override("solver.tag=");    // empty value = null
  Node r = doc.root();
  Node solver = r.child("solver");
  EXPECT_DOUBLE_EQ(solver.get<double>("cfl"), 0.5);
  EXPECT_EQ(solver.get<std::vector<int>>("grid"), (std::vector<int>{65, 128, 256}));
  EXPECT_EQ(r.at("agents").items()[1].get<int>("lr"), 7);
  EXPECT_EQ(r.at("agents").items()[0].get<int>("lr"), 1);
  EXPECT_DOUBLE_EQ(r.child("learner").child("optim").get<double>("lr"), 3e-4);
  EXPECT_TRUE(solver.at("tag").is_null());
  // Errors in overridden values say so instead of pointing at a file line.
  doc.set("solver.steps", "many");
  EXPECT_THAT(error_of([&] { solver.get<int>("steps"); }), HasSubstr("solver.steps: expected an integer, got \"many\" (from override)"));
}

TEST(Config, SetErrors) {
  auto doc = load_string("name: x\nlist: [1, 2]\n", "sig.yaml");
  EXPECT_THAT(error_of([&] { doc.set("name.sub", "1"); }), HasSubstr("sig.yaml: name.sub: cannot override: \"name\" is not a map"));
  EXPECT_THAT(error_of([&] { doc.set("list[5]", "1"); }), HasSubstr("\"list\" has no element [5]"));
  EXPECT_THAT(error_of([&] { doc.set("list.a", "1"); }), HasSubstr("\"list\" is not a map"));
  EXPECT_THAT(error_of([&] { doc.set("name[0]", "1"); }), HasSubstr("has no element [0]"));
  for (const char* bad : {"", "a.", ".a", "a..b", "a[", "a[x]", "a[]", "a[0]b"})
    EXPECT_THAT(error_of([&] { doc.set(bad, "1"); }), HasSubstr("invalid override path")) << bad;
  EXPECT_THAT(error_of([&] { doc.set("x", "[1, 2"); }), HasSubstr("x: invalid override value \"[1, 2\""));
  EXPECT_THAT(error_of([&] { doc.apply_override("novalue"); }), HasSubstr("expected key=value"));
  auto seq = load_string("[1, 2]");
  EXPECT_THAT(error_of([&] { seq.set("a", "1"); }), HasSubstr("the document root is not a map"));
}

TEST(Config, DumpReflectsOverrides) {
  auto doc = load_string("a: 1\n");
  doc.set("b.c", "[1, 2]");
  auto again = load_string(doc.dump());
  EXPECT_EQ(again.root().child("b").get<std::vector<int>>("c"), (std::vector<int>{1, 2}));
  EXPECT_EQ(again.root().get<int>("a"), 1);
}

}  // namespace
}  // namespace hjarl::config
