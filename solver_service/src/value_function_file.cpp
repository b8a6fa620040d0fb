#include "hjarl/hj/value_function_file.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <atomic>
#include <bit>
#include <cerrno>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <limits>
#include <optional>
#include <span>
#include <string_view>
#include <system_error>
#include <tuple>
#include <vector>

#include "hjarl/common/sha256.hpp"

namespace hjarl::hj {

namespace fs = std::filesystem;
using nlohmann::json;

// Arrays go to disk and into the hash as the in-memory bytes; a big-endian port would need byte swapping.
static_assert(std::endian::native == std::endian::little, "value-function files assume a little-endian host");

namespace {

constexpr std::size_t kIoChunk = std::size_t{1} << 26;                  // bounded reads/writes of huge arrays
constexpr std::uintmax_t kMaxSidecarBytes = std::uintmax_t{64} << 20;   // a sidecar is metadata, never this big
constexpr std::uint64_t kMaxNpyHeaderBytes = std::uint64_t{1} << 20;    // numpy headers are ~100 bytes
constexpr const char kNpyMagic[] = "\x93NUMPY";                         // 6 bytes + NUL
constexpr int kMaxJsonDepth = 256;

[[noreturn]] void fail(const fs::path& file, const std::string& what) {
  throw ValueFunctionFileError(file.string() + ": " + what);
}

// ---------------------------------------------------------------- sidecar keys

[[noreturn]] void key_error(const std::string& key, const std::string& what) {
  throw ValueFunctionFileError("key '" + key + "' " + what);
}

// `parent` names obj in messages: "" for the top level, "grid" for the grid object.
std::string key_path(const std::string& parent, const char* key) { return parent.empty() ? key : parent + "." + key; }

const json& need(const json& obj, const std::string& parent, const char* key) {
  if (!obj.is_object())
    throw ValueFunctionFileError((parent.empty() ? std::string("the document") : "key '" + parent + "'") +
                                 " must be an object, found " + obj.type_name());
  const auto it = obj.find(key);
  if (it == obj.end()) key_error(key_path(parent, key), "is missing");
  return *it;
}

[[noreturn]] void wrong_type(const std::string& key, const char* expected, const json& v) {
  key_error(key, std::string("must be ") + expected + ", found " + v.type_name());
}

std::string get_string(const json& obj, const std::string& parent, const char* key) {
  const json& v = need(obj, parent, key);
  if (!v.is_string()) wrong_type(key_path(parent, key), "a string", v);
  return v.get<std::string>();
}

double get_number(const json& v, const std::string& key) {
  if (!v.is_number()) wrong_type(key, "a number", v);
  return v.get<double>();
}

bool get_bool(const json& v, const std::string& key) {
  if (!v.is_boolean()) wrong_type(key, "a boolean", v);
  return v.get<bool>();
}

std::int64_t get_int(const json& v, const std::string& key, std::int64_t lo, std::int64_t hi) {
  if (!v.is_number_integer()) wrong_type(key, "an integer", v);
  // Unsigned values above INT64_MAX would wrap in get<int64_t>().
  if (v.is_number_unsigned() && v.get<std::uint64_t>() > static_cast<std::uint64_t>(hi))
    key_error(key, "is out of range: " + v.dump());
  const auto x = v.get<std::int64_t>();
  if (x < lo || x > hi) key_error(key, "is out of range: " + v.dump());
  return x;
}

template <class T, class Get>
std::vector<T> get_array(const json& v, const std::string& key, const char* expected, Get get) {
  if (!v.is_array()) wrong_type(key, expected, v);
  std::vector<T> out;
  out.reserve(v.size());
  for (std::size_t i = 0; i < v.size(); ++i) out.push_back(get(v[i], key + "[" + std::to_string(i) + "]"));
  return out;
}

std::vector<double> get_numbers(const json& v, const std::string& key) {
  return get_array<double>(v, key, "an array of numbers", get_number);
}

std::vector<int> get_ints(const json& v, const std::string& key) {
  return get_array<int>(v, key, "an array of integers", [](const json& e, const std::string& k) {
    return static_cast<int>(get_int(e, k, 0, std::numeric_limits<int>::max()));
  });
}

void require_finite(double x, const char* what) {
  if (!std::isfinite(x)) throw ValueFunctionFileError(std::string(what) + " is not finite; JSON cannot store it");
}

Grid grid_from_json_at(const json& j, const std::string& parent) {
  GridSpec spec;
  spec.lo = get_numbers(need(j, parent, "lo"), key_path(parent, "lo"));
  spec.hi = get_numbers(need(j, parent, "hi"), key_path(parent, "hi"));
  spec.points = get_ints(need(j, parent, "points"), key_path(parent, "points"));
  spec.periodic =
      get_array<bool>(need(j, parent, "periodic"), key_path(parent, "periodic"), "an array of booleans", get_bool);
  try {
    return Grid(spec);
  } catch (const std::invalid_argument& e) {
    throw ValueFunctionFileError((parent.empty() ? std::string("grid") : "key '" + parent + "'") + " is invalid: " +
                                 e.what());
  }
}

// ---------------------------------------------------------------- .npy header

std::string shape_text(const std::vector<std::int64_t>& shape) {
  std::string s = "(";
  for (std::size_t i = 0; i < shape.size(); ++i) s += (i ? ", " : "") + std::to_string(shape[i]);
  return s + (shape.size() == 1 ? ",)" : ")");
}

std::string npy_header(const std::vector<std::int64_t>& shape) {
  std::string dict = "{'descr': '<f4', 'fortran_order': False, 'shape': " + shape_text(shape) + ", }";
  // The spec pads with spaces and ends in '\n' so that the data starts on a 64-byte boundary.
  const std::size_t unpadded = 10 + dict.size() + 1;
  dict.append((64 - unpadded % 64) % 64, ' ');
  dict += '\n';
  std::string out(kNpyMagic, 6);
  out += '\x01';  // format 1.0: a 2-byte header length, which is plenty for up to 7 dimensions
  out += '\x00';
  out += static_cast<char>(dict.size() & 0xFF);
  out += static_cast<char>((dict.size() >> 8) & 0xFF);
  return out + dict;
}

// The header is a Python dict literal. This parses the subset numpy writes (strings, integers, True/False/None,
// tuples, lists, dicts) and rejects anything else, so garbage ends in an error rather than a guess.
struct PyValue {
  enum Kind { kStr, kInt, kBool, kNone, kSeq, kDict } kind = kNone;
  std::string str;
  std::int64_t integer = 0;
  bool boolean = false;
  std::vector<std::string> keys;  // kDict
  std::vector<PyValue> items;     // kSeq elements, or kDict values parallel to keys
};

class PyLiteralParser {
 public:
  explicit PyLiteralParser(std::string_view text) : s_(text) {}

  PyValue parse() {
    PyValue v = value(0);
    skip_space();
    if (pos_ != s_.size()) error("unexpected text after the dict");
    return v;
  }

 private:
  [[noreturn]] void error(const std::string& what) const {
    throw ValueFunctionFileError("malformed .npy header (" + what + " at offset " + std::to_string(pos_) + ")");
  }

  void skip_space() {
    while (pos_ < s_.size() && (s_[pos_] == ' ' || s_[pos_] == '\t' || s_[pos_] == '\n' || s_[pos_] == '\r')) ++pos_;
  }

  bool eat(char c) {
    skip_space();
    if (pos_ < s_.size() && s_[pos_] == c) {
      ++pos_;
      return true;
    }
    return false;
  }

  static std::string printable(char c) {
    const auto u = static_cast<unsigned char>(c);
    if (u >= 0x20 && u < 0x7F) return std::string("'") + c + "'";
    static constexpr char kHex[] = "0123456789abcdef";
    return std::string("byte 0x") + kHex[u >> 4] + kHex[u & 0xF];
  }

  PyValue value(int depth) {
    if (depth > 16) error("nesting too deep");
    skip_space();
    if (pos_ >= s_.size()) error("unexpected end");
    const char c = s_[pos_];
    if (c == '\'' || c == '"') {
      PyValue v;
      v.kind = PyValue::kStr;
      v.str = string_literal();
      return v;
    }
    if (c == '(') return sequence(depth, ')');
    if (c == '[') return sequence(depth, ']');
    if (c == '{') return dict(depth);
    if (c == '-' || (c >= '0' && c <= '9')) return integer();
    for (const auto& [word, kind, b] : {std::tuple{"True", PyValue::kBool, true}, std::tuple{"False", PyValue::kBool, false},
                                        std::tuple{"None", PyValue::kNone, false}}) {
      if (s_.substr(pos_, std::strlen(word)) == word) {
        pos_ += std::strlen(word);
        PyValue v;
        v.kind = kind;
        v.boolean = b;
        return v;
      }
    }
    error("unexpected " + printable(c));
  }

  std::string string_literal() {
    const char quote = s_[pos_++];
    std::string out;
    while (pos_ < s_.size() && s_[pos_] != quote) {
      if (s_[pos_] == '\\' && pos_ + 1 < s_.size()) ++pos_;
      out += s_[pos_++];
    }
    if (pos_ >= s_.size()) error("unterminated string");
    ++pos_;
    return out;
  }

  PyValue integer() {
    PyValue v;
    v.kind = PyValue::kInt;
    const bool negative = s_[pos_] == '-';
    if (negative) ++pos_;
    if (pos_ >= s_.size() || s_[pos_] < '0' || s_[pos_] > '9') error("expected a digit");
    std::uint64_t x = 0;
    while (pos_ < s_.size() && s_[pos_] >= '0' && s_[pos_] <= '9') {
      const unsigned digit = static_cast<unsigned>(s_[pos_++] - '0');
      if (x > (static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max()) - digit) / 10)
        error("integer too large");
      x = x * 10 + digit;
    }
    if (pos_ < s_.size() && (s_[pos_] == 'L' || s_[pos_] == 'l')) ++pos_;  // Python 2 longs, "(3L, 4L)"
    v.integer = negative ? -static_cast<std::int64_t>(x) : static_cast<std::int64_t>(x);
    return v;
  }

  PyValue sequence(int depth, char close) {
    ++pos_;
    PyValue v;
    v.kind = PyValue::kSeq;
    while (!eat(close)) {
      v.items.push_back(value(depth + 1));
      if (!eat(',')) {
        if (!eat(close)) error(std::string("expected ',' or '") + close + "'");
        break;
      }
    }
    return v;
  }

  PyValue dict(int depth) {
    ++pos_;
    PyValue v;
    v.kind = PyValue::kDict;
    while (!eat('}')) {
      skip_space();
      if (pos_ >= s_.size() || (s_[pos_] != '\'' && s_[pos_] != '"')) error("expected a string key");
      v.keys.push_back(string_literal());
      if (!eat(':')) error("expected ':'");
      v.items.push_back(value(depth + 1));
      if (!eat(',')) {
        if (!eat('}')) error("expected ',' or '}'");
        break;
      }
    }
    return v;
  }

  std::string_view s_;
  std::size_t pos_ = 0;
};

struct NpyHeader {
  std::vector<std::int64_t> shape;
  std::uint64_t data_offset = 0;
};

std::uint64_t little_endian(const unsigned char* p, int bytes) {
  std::uint64_t x = 0;
  for (int i = bytes - 1; i >= 0; --i) x = (x << 8) | p[i];
  return x;
}

// Errors thrown here carry no file name; the caller adds it.
NpyHeader read_npy_header(std::istream& in, std::uint64_t file_size) {
  unsigned char prefix[12];
  if (file_size < 10) throw ValueFunctionFileError("only " + std::to_string(file_size) + " bytes, too short for a .npy file");
  in.read(reinterpret_cast<char*>(prefix), 10);
  if (!in) throw ValueFunctionFileError("read error in the .npy header");
  if (std::memcmp(prefix, kNpyMagic, 6) != 0) throw ValueFunctionFileError("not a .npy file (bad magic bytes)");
  const int major = prefix[6], minor = prefix[7];
  int length_bytes = 0;
  if (major == 1) length_bytes = 2;
  else if (major == 2 || major == 3) length_bytes = 4;  // 3.0 only differs by allowing UTF-8 in the header
  else
    throw ValueFunctionFileError("unsupported .npy format version " + std::to_string(major) + "." + std::to_string(minor));
  if (length_bytes == 4) {
    if (file_size < 12) throw ValueFunctionFileError("truncated .npy header");
    in.read(reinterpret_cast<char*>(prefix + 10), 2);
    if (!in) throw ValueFunctionFileError("read error in the .npy header");
  }
  const std::uint64_t header_len = little_endian(prefix + 8, length_bytes);
  const std::uint64_t offset = 8 + static_cast<std::uint64_t>(length_bytes) + header_len;
  if (header_len > kMaxNpyHeaderBytes)
    throw ValueFunctionFileError("implausible .npy header length " + std::to_string(header_len));
  if (offset > file_size)
    throw ValueFunctionFileError("truncated: the .npy header needs " + std::to_string(offset) + " bytes, file has " +
                                 std::to_string(file_size));
  std::string text(header_len, '\0');
  in.read(text.data(), static_cast<std::streamsize>(header_len));
  if (!in) throw ValueFunctionFileError("read error in the .npy header");

  const PyValue dict = PyLiteralParser(text).parse();
  if (dict.kind != PyValue::kDict) throw ValueFunctionFileError("malformed .npy header (not a dict)");
  const PyValue *descr = nullptr, *fortran = nullptr, *shape = nullptr;
  for (std::size_t i = 0; i < dict.keys.size(); ++i) {
    const std::string& k = dict.keys[i];
    if (k == "descr") descr = &dict.items[i];
    else if (k == "fortran_order") fortran = &dict.items[i];
    else if (k == "shape") shape = &dict.items[i];
    else throw ValueFunctionFileError("unexpected key '" + k + "' in the .npy header");
  }
  if (!descr || !fortran || !shape)
    throw ValueFunctionFileError("the .npy header lacks '" +
                                 std::string(!descr ? "descr" : !fortran ? "fortran_order" : "shape") + "'");
  if (descr->kind != PyValue::kStr)
    throw ValueFunctionFileError("structured dtypes are not supported (expected descr '<f4', little-endian float32)");
  if (descr->str != "<f4")
    throw ValueFunctionFileError("dtype '" + descr->str + "' is not supported (expected '<f4', little-endian float32)");
  if (fortran->kind != PyValue::kBool) throw ValueFunctionFileError("malformed .npy header (fortran_order is not a bool)");
  if (fortran->boolean) throw ValueFunctionFileError("Fortran-order arrays are not supported (expected C order)");
  if (shape->kind != PyValue::kSeq) throw ValueFunctionFileError("malformed .npy header (shape is not a tuple)");
  NpyHeader h;
  for (const PyValue& e : shape->items) {
    if (e.kind != PyValue::kInt || e.integer < 0)
      throw ValueFunctionFileError("malformed .npy header (shape entries must be non-negative integers)");
    h.shape.push_back(e.integer);
  }
  h.data_offset = offset;
  return h;
}

// ---------------------------------------------------------------- reading

std::uint64_t file_size_of(const fs::path& file, const char* what) {
  std::error_code ec;
  const auto status = fs::status(file, ec);
  if (!fs::exists(status)) fail(file, std::string(what) + " not found");
  if (!fs::is_regular_file(status)) fail(file, "not a regular file");
  const auto size = fs::file_size(file, ec);
  if (ec) fail(file, "cannot read size: " + ec.message());
  return size;
}

std::ifstream open_in(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) fail(file, std::string("cannot open: ") + std::strerror(errno));
  return in;
}

// Reads a '<f4' array of the given shape into dests (consecutive pieces whose sizes add up to the element count)
// and checks its exact size and its SHA-256 against the sidecar.
void read_npy(const fs::path& file, const std::vector<std::int64_t>& expected_shape, std::span<const std::span<float>> dests,
              const std::string& expected_sha256, const fs::path& sidecar, const char* hash_key) {
  const std::uint64_t size = file_size_of(file, "value file");
  std::ifstream in = open_in(file);
  NpyHeader header;
  try {
    header = read_npy_header(in, size);
  } catch (const ValueFunctionFileError& e) {
    fail(file, e.what());
  }
  if (header.shape != expected_shape)
    fail(file, "array shape " + shape_text(header.shape) + " does not match shape " + shape_text(expected_shape) +
                   " from the grid in " + sidecar.string());
  // expected_shape comes from a validated grid (at most 2^40 nodes) and slice count, so this cannot overflow.
  std::uint64_t count = 1;
  for (const auto n : expected_shape) count *= static_cast<std::uint64_t>(n);
  const std::uint64_t expected_bytes = header.data_offset + count * sizeof(float);
  if (size != expected_bytes)
    fail(file, std::string(size < expected_bytes ? "truncated" : "trailing data") + ": expected " +
                   std::to_string(expected_bytes) + " bytes (header " + std::to_string(header.data_offset) + " + " +
                   std::to_string(count) + " float32), file has " + std::to_string(size));
  Sha256 hash;
  for (const std::span<float> dest : dests) {
    auto* p = reinterpret_cast<char*>(dest.data());
    std::size_t left = dest.size_bytes();
    while (left > 0) {
      const std::size_t n = left < kIoChunk ? left : kIoChunk;
      if (!in.read(p, static_cast<std::streamsize>(n))) fail(file, "read error (file changed while reading?)");
      hash.update(p, n);
      p += n;
      left -= n;
    }
  }
  const std::string actual = hash.final_hex();
  if (actual != expected_sha256)
    fail(file, "content hash mismatch: " + sidecar.string() + " has " + hash_key + " " + expected_sha256 +
                   " but the data hashes to " + actual + " (corrupted or replaced file)");
}

struct Sidecar {
  Grid grid;
  ValueFunctionInfo info;
  std::string values_sha256;
  std::string slices_sha256;
};

Sidecar parse_sidecar(const json& j) {
  Sidecar s;
  s.info = info_from_json(j);
  s.grid = grid_from_json_at(need(j, "", "grid"), "grid");
  if (const std::string dtype = get_string(j, "", "dtype"); dtype != "float32")
    key_error("dtype", "is '" + dtype + "', expected 'float32'");
  const auto shape = get_ints(need(j, "", "shape"), "shape");
  if (shape != s.grid.shape()) key_error("shape", need(j, "", "shape").dump() + " does not match grid.points");
  s.values_sha256 = get_string(j, "", "values_sha256");
  if (!s.info.slice_times.empty()) s.slices_sha256 = get_string(j, "", "slices_sha256");
  return s;
}

Sidecar read_sidecar(const fs::path& file) {
  const std::uint64_t size = file_size_of(file, "sidecar");
  if (size > kMaxSidecarBytes) fail(file, "sidecar of " + std::to_string(size) + " bytes is implausibly large");
  std::ifstream in = open_in(file);
  std::string text(size, '\0');
  if (!in.read(text.data(), static_cast<std::streamsize>(size))) fail(file, "read error");
  json j;
  try {
    // Bounded nesting: copying or printing a json value recurses, so a hostile "[[[[..." must stop here.
    j = json::parse(text, [](int depth, json::parse_event_t, json&) {
      if (depth > kMaxJsonDepth) throw ValueFunctionFileError("nested deeper than " + std::to_string(kMaxJsonDepth));
      return true;
    });
  } catch (const json::parse_error& e) {
    fail(file, std::string("sidecar is not valid JSON: ") + e.what());
  } catch (const ValueFunctionFileError& e) {
    fail(file, std::string("sidecar is not valid JSON: ") + e.what());
  }
  if (!j.is_object()) fail(file, std::string("sidecar must be a JSON object, found ") + j.type_name());
  try {
    return parse_sidecar(j);
  } catch (const ValueFunctionFileError& e) {
    fail(file, e.what());
  } catch (const json::exception& e) {  // not expected after the type checks, but never let one escape untagged
    fail(file, e.what());
  }
}

std::vector<std::int64_t> shape_of(const Grid& grid, std::optional<std::size_t> leading = std::nullopt) {
  std::vector<std::int64_t> shape;
  if (leading) shape.push_back(static_cast<std::int64_t>(*leading));
  for (const int n : grid.shape()) shape.push_back(n);
  return shape;
}

// ---------------------------------------------------------------- writing

// A file written under a unique temporary name next to its final name and renamed into place by commit().
// Until then the final name is untouched; the destructor removes an uncommitted temporary.
class TempFile {
 public:
  explicit TempFile(fs::path final_path) : final_(std::move(final_path)) {
    static std::atomic<unsigned> counter{0};
    for (int attempt = 0; fd_ < 0; ++attempt) {
      temp_ = final_;
      temp_ += ".tmp." + std::to_string(::getpid()) + "." + std::to_string(counter++);
      // O_EXCL: never clobber another writer's temporary; mode 0666 lets the umask decide as for any new file.
      fd_ = ::open(temp_.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
      if (fd_ < 0 && (errno != EEXIST || attempt > 100)) fail(temp_, std::string("cannot create: ") + std::strerror(errno));
    }
  }
  TempFile(const TempFile&) = delete;
  TempFile& operator=(const TempFile&) = delete;
  ~TempFile() {
    if (fd_ >= 0) ::close(fd_);
    if (!committed_) {
      std::error_code ec;
      fs::remove(temp_, ec);
    }
  }

  void write(const void* data, std::size_t bytes) {
    const auto* p = static_cast<const char*>(data);
    while (bytes > 0) {
      const ssize_t n = ::write(fd_, p, bytes < kIoChunk ? bytes : kIoChunk);
      if (n < 0 && errno == EINTR) continue;
      if (n <= 0) fail(temp_, std::string("write failed: ") + std::strerror(errno));
      p += n;
      bytes -= static_cast<std::size_t>(n);
    }
  }

  // Data must be on disk before the rename makes it visible, or a power loss could expose an empty file.
  void finish() {
    if (::fsync(fd_) != 0) fail(temp_, std::string("fsync failed: ") + std::strerror(errno));
    const int fd = fd_;
    fd_ = -1;
    if (::close(fd) != 0) fail(temp_, std::string("close failed: ") + std::strerror(errno));
  }

  void commit() {
    std::error_code ec;
    fs::rename(temp_, final_, ec);
    if (ec) fail(final_, "cannot rename " + temp_.string() + " into place: " + ec.message());
    committed_ = true;
  }

 private:
  fs::path final_, temp_;
  int fd_ = -1;
  bool committed_ = false;
};

std::string write_npy(TempFile& out, const std::vector<std::int64_t>& shape, std::span<const std::vector<float>> arrays) {
  const std::string header = npy_header(shape);
  out.write(header.data(), header.size());
  Sha256 hash;
  for (const auto& a : arrays) {
    out.write(a.data(), a.size() * sizeof(float));
    hash.update(a.data(), a.size() * sizeof(float));
  }
  out.finish();
  return hash.final_hex();
}

void remove_if_present(const fs::path& file) {
  std::error_code ec;
  fs::remove(file, ec);
  if (ec) fail(file, "cannot remove: " + ec.message());
}

void check_name(const std::string& name) {
  // The name becomes a file name in dir; anything that could escape dir or collide with <x>.slices.npy is refused.
  if (name.empty() || name == "." || name == ".." || name.find('/') != std::string::npos ||
      name.find('\0') != std::string::npos || name.ends_with(".slices"))
    throw ValueFunctionFileError("cannot save value function: name '" + name +
                                 "' is not a plain file name (non-empty, no '/', not ending in '.slices')");
}

}  // namespace

// ---------------------------------------------------------------- public

ValueFunctionPaths value_function_paths(const fs::path& path_or_stem) {
  std::string s = path_or_stem.string();
  const auto strip = [&s](std::string_view suffix) {
    if (!s.ends_with(suffix)) return false;
    s.erase(s.size() - suffix.size());
    return true;
  };
  if (!strip(".slices.npy") && !strip(".npy")) strip(".json");
  return {s + ".npy", s + ".json", s + ".slices.npy"};
}

json grid_to_json(const Grid& grid) {
  const GridSpec spec = grid.spec();
  return {{"lo", spec.lo}, {"hi", spec.hi}, {"points", spec.points}, {"periodic", spec.periodic}};
}

Grid grid_from_json(const json& j) { return grid_from_json_at(j, ""); }

json to_json(const ValueFunctionInfo& info, const Grid& grid) {
  require_finite(info.horizon, "horizon");
  require_finite(info.seconds, "seconds");
  if (info.level) require_finite(*info.level, "level");
  for (const double t : info.slice_times) require_finite(t, "a slice time");
  return {{"format", kValueFunctionFormat},
          {"format_version", kValueFunctionFormatVersion},
          {"name", info.name},
          {"system", info.system},
          {"parameters", info.parameters},
          {"mode", info.mode},
          {"horizon", info.horizon},
          {"scheme", info.scheme},
          {"level", info.level ? json(*info.level) : json(nullptr)},
          {"slice_times", info.slice_times},
          {"converged", info.converged},
          {"steps", info.steps},
          {"seconds", info.seconds},
          {"problem_hash", info.problem_hash},
          {"grid", grid_to_json(grid)},
          {"dtype", "float32"},
          {"shape", grid.shape()}};
}

ValueFunctionInfo info_from_json(const json& j) {
  if (const std::string format = get_string(j, "", "format"); format != kValueFunctionFormat)
    key_error("format", "is '" + format + "', expected '" + kValueFunctionFormat + "'");
  if (const auto version = get_int(need(j, "", "format_version"), "format_version", 0,
                                   std::numeric_limits<std::int64_t>::max());
      version != kValueFunctionFormatVersion)
    key_error("format_version", "is " + std::to_string(version) + "; this build reads version " +
                                    std::to_string(kValueFunctionFormatVersion));
  ValueFunctionInfo info;
  info.name = get_string(j, "", "name");
  info.system = get_string(j, "", "system");
  info.parameters = need(j, "", "parameters");  // free-form: whatever the system reported
  info.mode = get_string(j, "", "mode");
  info.horizon = get_number(need(j, "", "horizon"), "horizon");
  info.scheme = need(j, "", "scheme");
  if (const json& level = need(j, "", "level"); !level.is_null()) info.level = get_number(level, "level");
  info.slice_times = get_numbers(need(j, "", "slice_times"), "slice_times");
  info.converged = get_bool(need(j, "", "converged"), "converged");
  info.steps = get_int(need(j, "", "steps"), "steps", 0, std::numeric_limits<std::int64_t>::max());
  info.seconds = get_number(need(j, "", "seconds"), "seconds");
  info.problem_hash = get_string(j, "", "problem_hash");
  return info;
}

void save_value_function(const ValueFunction& vf, const fs::path& dir) {
  const ValueFunctionInfo& info = vf.info;
  check_name(info.name);
  const std::string what = "cannot save value function '" + info.name + "': ";
  if (vf.grid.ndim() == 0) throw ValueFunctionFileError(what + "the grid is empty");
  const auto n = static_cast<std::size_t>(vf.grid.size());
  if (vf.values.size() != n)
    throw ValueFunctionFileError(what + std::to_string(vf.values.size()) + " values for a grid of " + std::to_string(n) +
                                 " nodes");
  if (vf.slices.size() != info.slice_times.size())
    throw ValueFunctionFileError(what + std::to_string(vf.slices.size()) + " slices but " +
                                 std::to_string(info.slice_times.size()) + " slice times");
  for (std::size_t i = 0; i < vf.slices.size(); ++i)
    if (vf.slices[i].size() != n)
      throw ValueFunctionFileError(what + "slice " + std::to_string(i) + " has " + std::to_string(vf.slices[i].size()) +
                                   " values for a grid of " + std::to_string(n) + " nodes");
  json sidecar = to_json(info, vf.grid);

  const fs::path where = dir.empty() ? fs::path(".") : dir;
  std::error_code ec;
  fs::create_directories(where, ec);
  if (ec) fail(where, "cannot create directory: " + ec.message());
  const ValueFunctionPaths paths = value_function_paths(where / info.name);

  TempFile values(paths.values);
  sidecar["values_sha256"] = write_npy(values, shape_of(vf.grid), std::span(&vf.values, 1));
  std::optional<TempFile> slices;
  if (!vf.slices.empty()) {
    slices.emplace(paths.slices);
    sidecar["slices_sha256"] = write_npy(*slices, shape_of(vf.grid, vf.slices.size()), vf.slices);
  }
  std::string text;
  try {
    text = sidecar.dump(2) + "\n";
  } catch (const json::exception& e) {  // invalid UTF-8 in a name or in the parameters
    throw ValueFunctionFileError(what + "metadata cannot be written as JSON: " + e.what());
  }
  TempFile side(paths.sidecar);
  side.write(text.data(), text.size());
  side.finish();

  // Sidecar out first and in last: while the .npy files are being swapped, no sidecar vouches for them.
  remove_if_present(paths.sidecar);
  if (slices) slices->commit();
  else remove_if_present(paths.slices);  // a stale one from an earlier solve would only mislead
  values.commit();
  side.commit();
  // Persist the renames themselves; best effort, since some file systems refuse fsync on directories.
  if (const int fd = ::open(where.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC); fd >= 0) {
    ::fsync(fd);
    ::close(fd);
  }
}

ValueFunction load_value_function(const fs::path& path_or_stem, LoadOptions options) {
  const ValueFunctionPaths paths = value_function_paths(path_or_stem);
  Sidecar s = read_sidecar(paths.sidecar);
  if (options.expected_problem_hash && *options.expected_problem_hash != s.info.problem_hash)
    fail(paths.sidecar, "problem_hash mismatch: file has " + s.info.problem_hash + ", expected " +
                            *options.expected_problem_hash);
  ValueFunction vf;
  vf.grid = s.grid;
  const auto n = static_cast<std::size_t>(vf.grid.size());
  vf.values.resize(n);
  const std::span<float> dest(vf.values);
  read_npy(paths.values, shape_of(vf.grid), std::span(&dest, 1), s.values_sha256, paths.sidecar, "values_sha256");
  if (options.load_slices && !s.info.slice_times.empty()) {
    vf.slices.assign(s.info.slice_times.size(), std::vector<float>(n));
    std::vector<std::span<float>> dests(vf.slices.begin(), vf.slices.end());
    read_npy(paths.slices, shape_of(vf.grid, vf.slices.size()), dests, s.slices_sha256, paths.sidecar, "slices_sha256");
  }
  vf.info = std::move(s.info);
  return vf;
}

std::optional<ValueFunctionInfo> read_value_function_info(const fs::path& path_or_stem) {
  const ValueFunctionPaths paths = value_function_paths(path_or_stem);
  std::error_code ec;
  if (!fs::exists(paths.sidecar, ec)) return std::nullopt;
  return read_sidecar(paths.sidecar).info;
}

}  // namespace hjarl::hj
