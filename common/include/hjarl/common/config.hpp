// Strict, typed YAML configuration reading.
//
//   auto doc = hjarl::config::load_file("configs/sig.yaml");
//   for (const auto& kv : cli_overrides) doc.apply_override(kv);   // "solver.cfl=0.5"
//   auto solver = doc.root().child("solver");
//   double cfl = solver.get_in_range("cfl", 0.0, 1.0);
//   std::string scheme = solver.get_enum("spatial_scheme", {"upwind1", "eno2", "weno5"}, "weno5");
//   doc.check_all_used();   // any key nobody asked for is an error ("did you mean ...")
//
// Every error is a ConfigError whose message starts with the source and the key path, e.g.
//   configs/sig.yaml: solver.spatial_scheme: expected one of [upwind1, eno2, weno5], got "eno3" (line 12)
//
// Rules (deliberately strict):
//  * Scalars: bool accepts only true/false (also True/TRUE/False/FALSE; not yes/no/on/off/1/0).
//    Integers are decimal with optional sign; out-of-range values are rejected (no wrapping).
//    Doubles must be finite: .inf, .nan and overflowing literals are rejected.
//    Numbers and bools must be plain scalars ("5" in quotes is a string); strings accept any scalar.
//    A null value (`key:` or `key: ~`) is never a valid scalar.
//  * A null value is accepted where a map or sequence is expected and reads as empty.
//  * Duplicate map keys are rejected when loading.
//  * Every key looked up (get/has/at/child/...) is recorded in the Document; Node::finish() checks one
//    map and Document::check_all_used() the whole tree for keys that were never looked up.
//  * Not thread-safe; apply overrides before reading.
#pragma once

#include <cstdint>
#include <filesystem>
#include <initializer_list>
#include <memory>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include <yaml-cpp/yaml.h>

namespace hjarl::config {

class ConfigError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

namespace detail {
struct State;
template <class T, class... U>
inline constexpr bool one_of = (std::is_same_v<T, U> || ...);
template <class T>
struct is_vector : std::false_type {};
template <class T>
struct is_vector<std::vector<T>> : std::true_type {};
}  // namespace detail

template <class T>
concept Scalar = detail::one_of<T, bool, int, std::int64_t, std::uint64_t, double, std::string>;
template <class T>
concept Number = detail::one_of<T, int, std::int64_t, std::uint64_t, double>;
template <class T>
concept Value = Scalar<T> || (detail::is_vector<T>::value && Scalar<typename T::value_type>);

class Node {
 public:
  // Required key: throws "missing required key" if absent.
  template <Value T>
  T get(std::string_view key) const { return at(key).as<T>(); }
  // Optional key: default_value if absent; a present value must still be valid.
  template <Value T>
  T get(std::string_view key, T default_value) const {
    return has(key) ? get<T>(key) : std::move(default_value);
  }

  // Value in [lo, hi] (inclusive).
  template <Number T>
  T get_in_range(std::string_view key, T lo, T hi) const;
  template <Number T>
  T get_in_range(std::string_view key, T lo, T hi, T default_value) const {
    return has(key) ? get_in_range(key, lo, hi) : default_value;
  }
  // Strictly positive double.
  double get_positive(std::string_view key) const;
  double get_positive(std::string_view key, double default_value) const {
    return has(key) ? get_positive(key) : default_value;
  }

  std::string get_enum(std::string_view key, std::initializer_list<std::string_view> allowed) const;
  std::string get_enum(std::string_view key, std::initializer_list<std::string_view> allowed,
                       std::string_view default_value) const;

  bool has(std::string_view key) const;                    // key present (marks it used)
  Node at(std::string_view key) const;                     // required key, any kind of value
  Node child(std::string_view key) const;                  // required key whose value is a map
  std::optional<Node> optional_child(std::string_view key) const;  // absent -> nullopt

  std::vector<Node> items() const;       // elements of this sequence
  std::vector<std::string> keys() const; // keys of this map, all marked used (free-form maps)
  std::size_t size() const;              // number of elements / keys

  // Converts this node itself (e.g. an element of items()).
  template <Value T>
  T as() const {
    if constexpr (detail::is_vector<T>::value) {
      T out;
      for (const Node& item : items()) out.push_back(item.as<typename T::value_type>());
      return out;
    } else {
      T out{};
      parse(out);
      return out;
    }
  }

  // Throws on the first key of this map that was never looked up.
  void finish() const;
  // Throws a ConfigError for this node ("<source>: <path>: <message> (line N)"), for custom checks.
  [[noreturn]] void fail(std::string_view message) const;

  const std::string& path() const { return path_; }  // e.g. "a.b[2].c"; "" for the root
  bool is_map() const { return yaml_.IsMap(); }
  bool is_sequence() const { return yaml_.IsSequence(); }
  bool is_null() const { return yaml_.IsNull(); }

 private:
  friend class Document;
  Node(std::shared_ptr<detail::State> state, YAML::Node yaml, std::string path, YAML::Mark mark);
  std::optional<Node> find(std::string_view key) const;
  std::string key_path(std::string_view key) const;
  void parse(bool& out) const;
  void parse(int& out) const;
  void parse(std::int64_t& out) const;
  void parse(std::uint64_t& out) const;
  void parse(double& out) const;
  void parse(std::string& out) const;

  std::shared_ptr<detail::State> state_;
  YAML::Node yaml_;
  std::string path_;
  YAML::Mark mark_;
};

class Document {
 public:
  Node root() const;
  // Override a value: set("solver.cfl", "0.5"), set("grid.size", "[64, 64]"), set("agents[1].lr", "3e-4").
  // The value is parsed as YAML; missing intermediate maps are created; sequence indices must exist.
  void set(std::string_view dotted_path, std::string_view yaml_value);
  // "solver.cfl=0.5" -> set("solver.cfl", "0.5"); for --set command-line flags.
  void apply_override(std::string_view assignment);
  // Throws on the first key anywhere in the tree that was never looked up.
  void check_all_used() const;
  std::string dump() const;  // effective configuration (after overrides) as YAML
  const std::string& source() const;

 private:
  friend Document load_string(std::string_view yaml, std::string source);
  explicit Document(std::shared_ptr<detail::State> state) : state_(std::move(state)) {}
  std::shared_ptr<detail::State> state_;
};

Document load_file(const std::filesystem::path& path);
Document load_string(std::string_view yaml, std::string source = "<string>");

}  // namespace hjarl::config
