#pragma once
// Value functions on disk, as three files sharing a stem <dir>/<name>:
//   <name>.npy         the values: NumPy format 1.0, '<f4', C order, shape = grid shape (numpy.load reads it);
//   <name>.json        the sidecar: metadata, grid, shape and SHA-256 of the raw float32 little-endian bytes
//                      of each array (what np.load(f).tobytes() gives), so corruption is detected on load;
//   <name>.slices.npy  only when slices were saved: shape [k, grid...], slice i taken at slice_times[i].
// The sidecar is what says "a finished solve is here": it is written last and removed first when a solve
// is overwritten, so a sidecar on disk always describes complete .npy files next to it.
#include <filesystem>
#include <optional>
#include <stdexcept>
#include <string>

#include <nlohmann/json.hpp>

#include "hjarl/hj/grid.hpp"
#include "hjarl/hj/value_function.hpp"

namespace hjarl::hj {

inline constexpr const char* kValueFunctionFormat = "hjarl-value-function";
inline constexpr int kValueFunctionFormatVersion = 1;

// Every failure to save or load: missing, truncated, corrupted or malformed files, or a ValueFunction
// that cannot be written. The message names the file and the problem.
class ValueFunctionFileError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

struct LoadOptions {
  bool load_slices = false;  // when false, ValueFunction::slices stays empty (info.slice_times still says what is on disk)
  std::optional<std::string> expected_problem_hash{};  // when set, a sidecar with another problem_hash is refused
};

struct ValueFunctionPaths {
  std::filesystem::path values;   // <stem>.npy
  std::filesystem::path sidecar;  // <stem>.json
  std::filesystem::path slices;   // <stem>.slices.npy
};

// Accepts the stem, the .npy, the .slices.npy or the .json of a value function.
ValueFunctionPaths value_function_paths(const std::filesystem::path& path_or_stem);

// Writes <dir>/<name>.{npy,json[,slices.npy]} with name = vf.info.name, creating dir if needed. Each file is
// written to a temporary name, fsynced and renamed, so a crash never leaves a partial file under a final name.
// Throws ValueFunctionFileError if vf is inconsistent (value or slice counts, non-finite metadata, a name that
// is not a plain file name) or on I/O failure.
void save_value_function(const ValueFunction& vf, const std::filesystem::path& dir);

// Loads and verifies (sidecar keys and types, .npy header, shape against the grid, exact file size, hashes).
ValueFunction load_value_function(const std::filesystem::path& path_or_stem, LoadOptions options = {});

// Reads and validates only the sidecar: enough to decide whether an on-disk solve can be reused (compare
// problem_hash). nullopt when there is no sidecar; throws ValueFunctionFileError when it is malformed.
std::optional<ValueFunctionInfo> read_value_function_info(const std::filesystem::path& path_or_stem);

// Sidecar document without the content hashes (values_sha256, slices_sha256), which save_value_function adds.
// Throws ValueFunctionFileError on non-finite horizon, seconds, level or slice times (JSON cannot hold them).
nlohmann::json to_json(const ValueFunctionInfo& info, const Grid& grid);
// Reads the ValueFunctionInfo fields (and checks format/format_version) of a sidecar document. Throws
// ValueFunctionFileError naming the missing or mistyped key.
ValueFunctionInfo info_from_json(const nlohmann::json& sidecar);

// {"lo":[...],"hi":[...],"points":[...],"periodic":[...]}; doubles round-trip exactly.
nlohmann::json grid_to_json(const Grid& grid);
// Throws ValueFunctionFileError naming the key ("lo", ...) or relaying the Grid constructor's complaint.
Grid grid_from_json(const nlohmann::json& j);

}  // namespace hjarl::hj
