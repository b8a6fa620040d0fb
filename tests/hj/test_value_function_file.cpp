#include "hjarl/hj/value_function_file.hpp"

#include <unistd.h>

#include <algorithm>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <random>
#include <sstream>
#include <string>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "hjarl/common/sha256.hpp"

namespace hjarl::hj {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;
using ::testing::HasSubstr;

constexpr const char* kPython = "/usr/bin/python3";

// 5x4x3 grid, the middle dimension periodic; value k = 0.25 k - 7 (exact in float32, easy to recompute in Python),
// slice m = values + 100 (m + 1).
ValueFunction make_value_function(bool with_slices = true) {
  ValueFunction vf;
  vf.grid = Grid(GridSpec{{-1.0, 0.0, -2.5}, {1.0, 6.283185307179586, 2.5}, {5, 4, 3}, {false, true, false}});
  for (Index k = 0; k < vf.grid.size(); ++k) vf.values.push_back(0.25f * static_cast<float>(k) - 7.0f);
  ValueFunctionInfo& info = vf.info;
  info.name = "test_vf";
  info.system = "sig_1v1";
  info.parameters = {{"speed", 1.2}, {"radius", 0.3}, {"bounds", {-1, 1}}};
  info.mode = "brt";
  info.horizon = 1.5;
  info.scheme = {{"spatial", "weno5"}, {"time", "tvd_rk3"}, {"cfl", 0.8}};
  info.level = 0.2;
  info.converged = true;
  info.steps = 123;
  info.seconds = 4.5;
  info.problem_hash = sha256_hex("problem");
  if (with_slices) {
    info.slice_times = {0.75, 1.5};
    for (int m = 0; m < 2; ++m) {
      auto s = vf.values;
      for (float& v : s) v += 100.0f * static_cast<float>(m + 1);
      vf.slices.push_back(std::move(s));
    }
  }
  return vf;
}

template <class F>
std::string error_of(F&& f) {
  try {
    f();
  } catch (const ValueFunctionFileError& e) {
    return e.what();
  }
  ADD_FAILURE() << "expected a ValueFunctionFileError";
  return {};
}

std::string read_bytes(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void write_bytes(const fs::path& p, const std::string& bytes) {
  std::ofstream out(p, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

// A format-1.0 .npy with an arbitrary header dict and payload_bytes zero bytes of data.
std::string npy_bytes(std::string dict, std::size_t payload_bytes) {
  dict.append((64 - (10 + dict.size() + 1) % 64) % 64, ' ');
  dict += '\n';
  std::string out("\x93NUMPY\x01\x00", 8);
  out += static_cast<char>(dict.size() & 0xFF);
  out += static_cast<char>(dict.size() >> 8);
  return out + dict + std::string(payload_bytes, '\0');
}

class ValueFunctionFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("hjarl_vff_" + std::to_string(::getpid()) + "_" +
                                        ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
    vf_ = make_value_function();
    save_value_function(vf_, dir_);
    paths_ = value_function_paths(dir_ / "test_vf");
  }
  void TearDown() override { fs::remove_all(dir_); }

  json sidecar() const { return json::parse(read_bytes(paths_.sidecar)); }
  void edit_sidecar(const std::function<void(json&)>& edit) const {
    json j = sidecar();
    edit(j);
    write_bytes(paths_.sidecar, j.dump(2));
  }
  std::string load_error(LoadOptions options = {}) const {
    return error_of([&] { load_value_function(dir_ / "test_vf", options); });
  }

  fs::path dir_;
  ValueFunction vf_;
  ValueFunctionPaths paths_;
};

TEST_F(ValueFunctionFileTest, RoundTripsValuesSlicesAndMetadata) {
  const ValueFunction back = load_value_function(dir_ / "test_vf", {.load_slices = true});
  EXPECT_TRUE(back.grid == vf_.grid);
  EXPECT_FALSE(back.grid.periodic(0));
  EXPECT_TRUE(back.grid.periodic(1));
  EXPECT_FALSE(back.grid.periodic(2));
  EXPECT_EQ(back.grid.hi(1), 6.283185307179586);  // doubles survive JSON exactly
  EXPECT_EQ(back.values, vf_.values);
  EXPECT_EQ(back.slices, vf_.slices);
  const ValueFunctionInfo &a = back.info, &b = vf_.info;
  EXPECT_EQ(a.name, b.name);
  EXPECT_EQ(a.system, b.system);
  EXPECT_EQ(a.parameters, b.parameters);
  EXPECT_EQ(a.mode, b.mode);
  EXPECT_EQ(a.horizon, b.horizon);
  EXPECT_EQ(a.scheme, b.scheme);
  EXPECT_EQ(a.level, b.level);
  EXPECT_EQ(a.slice_times, b.slice_times);
  EXPECT_EQ(a.converged, b.converged);
  EXPECT_EQ(a.steps, b.steps);
  EXPECT_EQ(a.seconds, b.seconds);
  EXPECT_EQ(a.problem_hash, b.problem_hash);

  // Any of the three file names or the stem designates the same value function.
  for (const fs::path& p : {paths_.values, paths_.sidecar, paths_.slices})
    EXPECT_EQ(load_value_function(p).values, vf_.values) << p;
  EXPECT_TRUE(load_value_function(paths_.values).slices.empty());  // slices only on request
}

TEST_F(ValueFunctionFileTest, WritesAlignedHeaderSidecarAndNoTemporaries) {
  const std::string npy = read_bytes(paths_.values);
  ASSERT_GE(npy.size(), 10u);
  EXPECT_EQ(npy.substr(0, 8), std::string("\x93NUMPY\x01\x00", 8));
  const std::size_t offset = 10 + static_cast<unsigned char>(npy[8]) + 256u * static_cast<unsigned char>(npy[9]);
  EXPECT_EQ(offset % 64, 0u);
  EXPECT_EQ(npy[offset - 1], '\n');
  EXPECT_EQ(npy.size(), offset + 60 * sizeof(float));
  EXPECT_THAT(npy.substr(10, offset - 10), HasSubstr("'shape': (5, 4, 3)"));

  const json j = sidecar();
  EXPECT_EQ(j["format"], "hjarl-value-function");
  EXPECT_EQ(j["format_version"], 1);
  EXPECT_EQ(j["dtype"], "float32");
  EXPECT_EQ(j["shape"], json({5, 4, 3}));
  EXPECT_EQ(j["grid"]["periodic"], json({false, true, false}));
  EXPECT_EQ(j["values_sha256"], sha256_hex(vf_.values.data(), vf_.values.size() * sizeof(float)));
  EXPECT_TRUE(j["slices_sha256"].is_string());

  std::vector<std::string> names;
  for (const auto& e : fs::directory_iterator(dir_)) names.push_back(e.path().filename().string());
  std::sort(names.begin(), names.end());
  EXPECT_EQ(names, (std::vector<std::string>{"test_vf.json", "test_vf.npy", "test_vf.slices.npy"}));
}

TEST_F(ValueFunctionFileTest, OverwriteWithoutSlicesOrLevelDropsStaleSlices) {
  ValueFunction vf = make_value_function(/*with_slices=*/false);
  vf.info.level.reset();
  vf.values[7] = 42.0f;
  save_value_function(vf, dir_);
  EXPECT_FALSE(fs::exists(paths_.slices));
  EXPECT_TRUE(sidecar()["level"].is_null());
  EXPECT_FALSE(sidecar().contains("slices_sha256"));
  const ValueFunction back = load_value_function(dir_ / "test_vf", {.load_slices = true});
  EXPECT_EQ(back.values, vf.values);
  EXPECT_TRUE(back.slices.empty());
  EXPECT_FALSE(back.info.level.has_value());
}

TEST_F(ValueFunctionFileTest, ReadInfoAndProblemHashCheck) {
  const auto info = read_value_function_info(paths_.sidecar);
  ASSERT_TRUE(info.has_value());
  EXPECT_EQ(info->problem_hash, vf_.info.problem_hash);
  EXPECT_FALSE(read_value_function_info(dir_ / "absent").has_value());

  EXPECT_NO_THROW(load_value_function(dir_ / "test_vf", {.expected_problem_hash = vf_.info.problem_hash}));
  const std::string other = sha256_hex("other problem");
  const std::string msg = load_error({.expected_problem_hash = other});
  EXPECT_THAT(msg, HasSubstr("problem_hash mismatch"));
  EXPECT_THAT(msg, HasSubstr(other));
  EXPECT_THAT(msg, HasSubstr(vf_.info.problem_hash));
}

TEST_F(ValueFunctionFileTest, NumpyReadsTheFiles) {
  if (std::system((std::string(kPython) + " -c 'import numpy' > /dev/null 2>&1").c_str()) != 0)
    GTEST_SKIP() << kPython << " has no numpy";
  const fs::path script = dir_ / "check.py", log = dir_ / "check.log";
  write_bytes(script, R"(
import hashlib, json, sys
import numpy as np
d = sys.argv[1]
side = json.load(open(d + "/test_vf.json"))
a = np.load(d + "/test_vf.npy")
assert a.dtype == np.float32, a.dtype
assert a.shape == (5, 4, 3) == tuple(side["shape"]), a.shape
assert a.flags.c_contiguous
assert a[0, 0, 0] == -7.0 and a[1, 2, 1] == 0.25 * (12 + 6 + 1) - 7 and a[4, 3, 2] == 0.25 * 59 - 7, a
assert (a == (np.arange(60, dtype=np.float32) * 0.25 - 7).reshape(5, 4, 3)).all()
assert hashlib.sha256(a.tobytes()).hexdigest() == side["values_sha256"]
s = np.load(d + "/test_vf.slices.npy")
assert s.dtype == np.float32 and s.shape == (2, 5, 4, 3), (s.dtype, s.shape)
assert (s[1] == a + 200).all()
assert hashlib.sha256(s.tobytes()).hexdigest() == side["slices_sha256"]
# Files numpy writes itself, for the C++ side to read: same values, then the wrong dtype and order.
np.save(d + "/np_vf.npy", a)
np.save(d + "/f8.npy", a.astype(np.float64))
np.save(d + "/fortran.npy", np.asfortranarray(a))
)");
  const std::string cmd = std::string(kPython) + " " + script.string() + " " + dir_.string() + " > " + log.string() + " 2>&1";
  ASSERT_EQ(std::system(cmd.c_str()), 0) << read_bytes(log);

  // numpy's own header layout must load too; reuse our sidecar for the numpy-written copies.
  for (const char* stem : {"np_vf", "f8", "fortran"}) fs::copy_file(paths_.sidecar, dir_ / (std::string(stem) + ".json"));
  EXPECT_EQ(load_value_function(dir_ / "np_vf").values, vf_.values);
  EXPECT_THAT(error_of([&] { load_value_function(dir_ / "f8"); }), HasSubstr("dtype '<f8' is not supported"));
  EXPECT_THAT(error_of([&] { load_value_function(dir_ / "fortran"); }), HasSubstr("Fortran-order"));
}

TEST_F(ValueFunctionFileTest, TruncatedNpy) {
  const auto size = fs::file_size(paths_.values);
  fs::resize_file(paths_.values, size - 4);
  const std::string msg = load_error();
  EXPECT_THAT(msg, HasSubstr(paths_.values.string()));
  EXPECT_THAT(msg, HasSubstr("truncated: expected " + std::to_string(size) + " bytes"));
  EXPECT_THAT(msg, HasSubstr("file has " + std::to_string(size - 4)));

  fs::resize_file(paths_.values, 5);
  EXPECT_THAT(load_error(), HasSubstr("too short"));
  save_value_function(vf_, dir_);
  fs::resize_file(paths_.values, 30);  // inside the header
  EXPECT_THAT(load_error(), HasSubstr("truncated"));

  // Truncated slices are only noticed when they are asked for.
  fs::remove(paths_.values);
  save_value_function(vf_, dir_);
  fs::resize_file(paths_.slices, fs::file_size(paths_.slices) - 1);
  EXPECT_NO_THROW(load_value_function(dir_ / "test_vf"));
  EXPECT_THAT(load_error({.load_slices = true}), HasSubstr("truncated"));
}

TEST_F(ValueFunctionFileTest, FlippedByteIsAHashMismatch) {
  std::string npy = read_bytes(paths_.values);
  npy[npy.size() - 9] ^= 0x01;
  write_bytes(paths_.values, npy);
  const std::string msg = load_error();
  EXPECT_THAT(msg, HasSubstr("hash mismatch"));
  EXPECT_THAT(msg, HasSubstr(sidecar()["values_sha256"].get<std::string>()));
  EXPECT_THAT(msg, HasSubstr(sha256_hex(npy.data() + npy.size() - 240, 240)));  // the actual data hash
}

TEST_F(ValueFunctionFileTest, WrongDtypeHeader) {
  write_bytes(paths_.values, npy_bytes("{'descr': '<f8', 'fortran_order': False, 'shape': (5, 4, 3), }", 60 * 8));
  const std::string msg = load_error();
  EXPECT_THAT(msg, HasSubstr("dtype '<f8' is not supported"));
  EXPECT_THAT(msg, HasSubstr(paths_.values.string()));
  write_bytes(paths_.values, npy_bytes("{'descr': [('x', '<f4')], 'fortran_order': False, 'shape': (5, 4, 3), }", 240));
  EXPECT_THAT(load_error(), HasSubstr("structured dtypes are not supported"));
}

TEST_F(ValueFunctionFileTest, ShapeMismatchWithSidecar) {
  write_bytes(paths_.values, npy_bytes("{'descr': '<f4', 'fortran_order': False, 'shape': (5, 4, 2), }", 40 * 4));
  EXPECT_THAT(load_error(), HasSubstr("array shape (5, 4, 2) does not match shape (5, 4, 3)"));
  write_bytes(paths_.values, npy_bytes("{'descr': '<f4', 'fortran_order': False, 'shape': (60,), }", 60 * 4));
  EXPECT_THAT(load_error(), HasSubstr("array shape (60,) does not match"));

  edit_sidecar([](json& j) { j["shape"] = {5, 4, 4}; });
  EXPECT_THAT(load_error(), HasSubstr("key 'shape' [5,4,4] does not match grid.points"));
}

TEST_F(ValueFunctionFileTest, MissingFiles) {
  fs::remove(paths_.sidecar);
  const std::string msg = load_error();
  EXPECT_THAT(msg, HasSubstr(paths_.sidecar.string()));
  EXPECT_THAT(msg, HasSubstr("sidecar not found"));
  EXPECT_FALSE(read_value_function_info(dir_ / "test_vf").has_value());

  save_value_function(vf_, dir_);
  fs::remove(paths_.values);
  EXPECT_THAT(load_error(), HasSubstr("value file not found"));
  EXPECT_TRUE(read_value_function_info(dir_ / "test_vf").has_value());  // the sidecar alone still describes it
}

TEST_F(ValueFunctionFileTest, SidecarMissingKey) {
  edit_sidecar([](json& j) { j.erase("steps"); });
  std::string msg = load_error();
  EXPECT_THAT(msg, HasSubstr(paths_.sidecar.string()));
  EXPECT_THAT(msg, HasSubstr("key 'steps' is missing"));
  EXPECT_THAT(error_of([&] { read_value_function_info(dir_ / "test_vf"); }), HasSubstr("key 'steps' is missing"));

  save_value_function(vf_, dir_);
  edit_sidecar([](json& j) { j["grid"].erase("periodic"); });
  EXPECT_THAT(load_error(), HasSubstr("key 'grid.periodic' is missing"));

  save_value_function(vf_, dir_);
  edit_sidecar([](json& j) { j.erase("slices_sha256"); });
  EXPECT_THAT(load_error(), HasSubstr("key 'slices_sha256' is missing"));
}

TEST_F(ValueFunctionFileTest, SidecarWrongType) {
  edit_sidecar([](json& j) { j["horizon"] = "long"; });
  std::string msg = load_error();
  EXPECT_THAT(msg, HasSubstr(paths_.sidecar.string()));
  EXPECT_THAT(msg, HasSubstr("key 'horizon' must be a number, found string"));

  save_value_function(vf_, dir_);
  edit_sidecar([](json& j) { j["grid"]["points"][1] = 4.5; });
  EXPECT_THAT(load_error(), HasSubstr("key 'grid.points[1]' must be an integer, found number"));

  save_value_function(vf_, dir_);
  edit_sidecar([](json& j) { j["converged"] = 1; });
  EXPECT_THAT(load_error(), HasSubstr("key 'converged' must be a boolean"));

  save_value_function(vf_, dir_);
  edit_sidecar([](json& j) { j["grid"]["points"][0] = 1; });
  EXPECT_THAT(load_error(), HasSubstr("key 'grid' is invalid: grid: dimension 0: needs at least 2 points"));

  save_value_function(vf_, dir_);
  edit_sidecar([](json& j) { j["format_version"] = 2; });
  EXPECT_THAT(load_error(), HasSubstr("key 'format_version' is 2"));

  write_bytes(paths_.sidecar, "[1, 2]");
  EXPECT_THAT(load_error(), HasSubstr("sidecar must be a JSON object, found array"));
}

TEST_F(ValueFunctionFileTest, GarbageFiles) {
  std::mt19937 rng(12345);
  std::string garbage(4096, '\0');
  for (char& c : garbage) c = static_cast<char>(rng());
  write_bytes(paths_.values, garbage);
  EXPECT_THAT(load_error(), HasSubstr("not a .npy file (bad magic bytes)"));
  write_bytes(paths_.values, std::string("\x93NUMPY\x01\x00\x20\x00", 10) + garbage.substr(0, 32));
  EXPECT_THAT(load_error(), HasSubstr("malformed .npy header"));
  write_bytes(paths_.values, std::string("\x93NUMPY\x07\x00\x20\x00", 10) + garbage.substr(0, 32));
  EXPECT_THAT(load_error(), HasSubstr("unsupported .npy format version 7.0"));

  write_bytes(paths_.sidecar, garbage);
  EXPECT_THAT(load_error(), HasSubstr("sidecar is not valid JSON"));
  write_bytes(paths_.sidecar, std::string(100000, '[') + std::string(100000, ']'));
  EXPECT_THAT(load_error(), HasSubstr("nested deeper than"));
}

TEST_F(ValueFunctionFileTest, CorruptedBytesNeverEscapeAsOtherErrors) {
  // Random byte changes to the .npy prefix and header, or anywhere in the sidecar, either still load or fail with
  // ValueFunctionFileError; any other exception (or a crash) fails the test.
  const auto mutate = [](const fs::path& file, std::size_t span, std::mt19937& rng, auto&& load) {
    const std::string good = read_bytes(file);
    for (int trial = 0; trial < 300; ++trial) {
      std::string bad = good;
      for (int k = 0; k < 1 + trial % 3; ++k) bad[rng() % std::min(span, bad.size())] = static_cast<char>(rng());
      write_bytes(file, bad);
      try {
        load();
      } catch (const ValueFunctionFileError&) {
      }
    }
    write_bytes(file, good);
  };
  std::mt19937 rng(7);
  const auto load = [&] { load_value_function(dir_ / "test_vf", {.load_slices = true}); };
  mutate(paths_.values, 128, rng, load);
  mutate(paths_.slices, 128, rng, load);
  mutate(paths_.sidecar, std::string::npos, rng, load);
  mutate(paths_.sidecar, std::string::npos, rng, [&] { read_value_function_info(dir_ / "test_vf"); });
}

TEST_F(ValueFunctionFileTest, RefusesToSaveInconsistentValueFunctions) {
  ValueFunction vf = make_value_function();
  vf.values.pop_back();
  EXPECT_THAT(error_of([&] { save_value_function(vf, dir_); }), HasSubstr("59 values for a grid of 60 nodes"));
  vf = make_value_function();
  vf.slices.pop_back();
  EXPECT_THAT(error_of([&] { save_value_function(vf, dir_); }), HasSubstr("1 slices but 2 slice times"));
  vf = make_value_function();
  vf.info.name = "../escape";
  EXPECT_THAT(error_of([&] { save_value_function(vf, dir_); }), HasSubstr("not a plain file name"));
  vf = make_value_function();
  vf.info.horizon = std::numeric_limits<double>::infinity();
  EXPECT_THAT(error_of([&] { save_value_function(vf, dir_); }), HasSubstr("horizon is not finite"));
  // A refused save leaves the previous files intact.
  EXPECT_EQ(load_value_function(dir_ / "test_vf").values, vf_.values);
}

TEST(GridJson, RoundTripAndErrors) {
  const Grid g(GridSpec{{-3.0, 0.1}, {3.0, 0.7}, {7, 9}, {true, false}});
  EXPECT_TRUE(grid_from_json(grid_to_json(g)) == g);
  json j = grid_to_json(g);
  j["lo"] = "x";
  EXPECT_THAT(error_of([&] { grid_from_json(j); }), HasSubstr("key 'lo' must be an array of numbers"));
  EXPECT_THAT(error_of([&] { grid_from_json(json::array()); }), HasSubstr("the document must be an object, found array"));
  j = grid_to_json(g);
  j["hi"][0] = -4.0;
  EXPECT_THAT(error_of([&] { grid_from_json(j); }), HasSubstr("grid is invalid: grid: dimension 0"));
}

}  // namespace
}  // namespace hjarl::hj
