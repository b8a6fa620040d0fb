#include "hjarl/common/config.hpp"

#include <algorithm>
#include <charconv>
#include <cctype>
#include <cmath>
#include <cstring>
#include <fstream>
#include <iterator>
#include <limits>
#include <map>
#include <numeric>
#include <set>

namespace hjarl::config {

namespace detail {
struct State {
  std::string source;
  YAML::Node root;
  std::map<std::string, std::set<std::string>> requested;  // map path -> keys looked up in it
  std::vector<std::string> overrides;                      // paths replaced by Document::set
};
}  // namespace detail

namespace {

using detail::State;

template <class... A>
std::string cat(const A&... parts) {
  std::string s;
  (s.append(parts), ...);
  return s;
}

std::string quote(std::string_view s) { return cat("\"", s, "\""); }

template <class T>
std::string num(T v) {
  char buf[64];
  auto res = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, res.ptr);
}

std::string join(const std::string& path, std::string_view key) {
  return path.empty() ? std::string(key) : cat(path, ".", key);
}

std::string describe(const YAML::Node& n) {
  if (n.IsNull()) return "null";
  if (n.IsMap()) return "a map";
  if (n.IsSequence()) return "a sequence";
  return quote(n.Scalar());
}

// path equals prefix or lies below it ("a.b" is under "a", "a[1]" is under "a", "ab" is not).
bool is_under(std::string_view path, std::string_view prefix) {
  return path.starts_with(prefix) &&
         (path.size() == prefix.size() || path[prefix.size()] == '.' || path[prefix.size()] == '[');
}

[[noreturn]] void throw_at(const State& st, const std::string& path, const YAML::Mark& mark,
                           std::string_view message) {
  std::string what = cat(st.source, ": ", path, path.empty() ? "" : ": ", message);
  if (std::any_of(st.overrides.begin(), st.overrides.end(),
                  [&](const std::string& o) { return is_under(path, o); }))
    what += " (from override)";
  else if (!mark.is_null())
    what += cat(" (line ", num(mark.line + 1), ")");
  throw ConfigError(what);
}

std::size_t edit_distance(std::string_view a, std::string_view b) {
  std::vector<std::size_t> row(b.size() + 1);
  std::iota(row.begin(), row.end(), std::size_t{0});
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diag = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (a[i - 1] != b[j - 1] ? 1u : 0u)});
      diag = up;
    }
  }
  return row[b.size()];
}

std::string unknown_key_message(const std::string& key, const std::set<std::string>& known) {
  std::string best;
  std::size_t best_distance = 3;
  for (const std::string& k : known) {
    std::size_t d = edit_distance(key, k);
    if (d < best_distance && d < key.size()) best = k, best_distance = d;
  }
  if (!best.empty()) return cat("unknown key (did you mean ", quote(best), "?)");
  if (known.empty()) return "unknown key";
  std::string list;
  for (const std::string& k : known) list += cat(list.empty() ? "" : ", ", k);
  return cat("unknown key (known keys: ", list, ")");
}

void check_unused(const State& st, const YAML::Node& node, const std::string& path, bool recursive) {
  if (node.IsSequence() && recursive) {
    std::size_t i = 0;
    for (const YAML::Node& item : node) check_unused(st, item, cat(path, "[", num(i++), "]"), true);
  }
  if (!node.IsMap()) return;
  static const std::set<std::string> none;
  auto found = st.requested.find(path);
  const std::set<std::string>& known = found == st.requested.end() ? none : found->second;
  for (const auto& kv : node) {
    const std::string& key = kv.first.Scalar();
    const std::string child = join(path, key);
    if (!known.contains(key)) throw_at(st, child, kv.first.Mark(), unknown_key_message(key, known));
    if (recursive) check_unused(st, kv.second, child, true);
  }
}

// Rejects duplicate and non-scalar map keys (yaml-cpp silently accepts both).
void validate(const State& st, const YAML::Node& node, const std::string& path) {
  std::size_t i = 0;
  if (node.IsSequence())
    for (const YAML::Node& item : node) validate(st, item, cat(path, "[", num(i++), "]"));
  if (!node.IsMap()) return;
  std::set<std::string> seen;
  for (const auto& kv : node) {
    if (!kv.first.IsScalar()) throw_at(st, path, kv.first.Mark(), "map keys must be scalars");
    const std::string child = join(path, kv.first.Scalar());
    if (!seen.insert(kv.first.Scalar()).second) throw_at(st, child, kv.first.Mark(), "duplicate key");
    validate(st, kv.second, child);
  }
}

std::string location(const YAML::Mark& mark) {
  return mark.is_null() ? "" : cat(" (line ", num(mark.line + 1), ", column ", num(mark.column + 1), ")");
}

// Text of a plain (unquoted) scalar, for numbers and booleans.
const std::string& plain_scalar(const Node& self, const YAML::Node& y, std::string_view what) {
  if (!y.IsScalar()) self.fail(cat("expected ", what, ", got ", describe(y)));
  if (y.Tag() == "!") self.fail(cat("expected ", what, ", got ", quote(y.Scalar()), " (a quoted string)"));
  return y.Scalar();
}

// Drops a leading '+' (YAML allows it, std::from_chars does not).
std::string_view strip_plus(std::string_view s) {
  if (s.size() > 1 && s[0] == '+' && s[1] != '-' && s[1] != '+') s.remove_prefix(1);
  return s;
}

template <class T>
void parse_integer(const Node& self, const YAML::Node& y, T& out) {
  const std::string& text = plain_scalar(self, y, "an integer");
  std::string_view s = strip_plus(text);
  auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), out);
  if (ec == std::errc() && ptr == s.data() + s.size()) return;
  if (ec == std::errc::result_out_of_range)
    self.fail(cat("integer out of range [", num(std::numeric_limits<T>::min()), ", ",
                  num(std::numeric_limits<T>::max()), "], got ", quote(text)));
  if (std::is_unsigned_v<T> && s.starts_with('-'))
    self.fail(cat("expected a non-negative integer, got ", quote(text)));
  self.fail(cat("expected an integer, got ", quote(text)));
}

}  // namespace

// ---------------------------------------------------------------------------------------------- Node

Node::Node(std::shared_ptr<detail::State> state, YAML::Node yaml, std::string path, YAML::Mark mark)
    : state_(std::move(state)), yaml_(std::move(yaml)), path_(std::move(path)), mark_(mark) {}

void Node::fail(std::string_view message) const { throw_at(*state_, path_, mark_, message); }

std::string Node::key_path(std::string_view key) const { return join(path_, key); }

std::optional<Node> Node::find(std::string_view key) const {
  state_->requested[path_].insert(std::string(key));
  if (yaml_.IsNull()) return std::nullopt;
  if (!yaml_.IsMap()) fail(cat("expected a map, got ", describe(yaml_)));
  for (const auto& kv : yaml_)
    if (kv.first.Scalar() == key) return Node(state_, kv.second, key_path(key), kv.first.Mark());
  return std::nullopt;
}

bool Node::has(std::string_view key) const { return find(key).has_value(); }

Node Node::at(std::string_view key) const {
  std::optional<Node> n = find(key);
  if (!n) throw_at(*state_, key_path(key), mark_, "missing required key");
  return *n;
}

Node Node::child(std::string_view key) const {
  Node n = at(key);
  if (!n.is_map() && !n.is_null()) n.fail(cat("expected a map, got ", describe(n.yaml_)));
  return n;
}

std::optional<Node> Node::optional_child(std::string_view key) const {
  return has(key) ? std::optional<Node>(child(key)) : std::nullopt;
}

std::vector<Node> Node::items() const {
  std::vector<Node> out;
  if (yaml_.IsNull()) return out;
  if (!yaml_.IsSequence()) fail(cat("expected a sequence, got ", describe(yaml_)));
  for (const YAML::Node& item : yaml_)
    out.push_back(Node(state_, item, cat(path_, "[", num(out.size()), "]"), item.Mark()));
  return out;
}

std::vector<std::string> Node::keys() const {
  std::vector<std::string> out;
  if (yaml_.IsNull()) return out;
  if (!yaml_.IsMap()) fail(cat("expected a map, got ", describe(yaml_)));
  for (const auto& kv : yaml_) out.push_back(kv.first.Scalar());
  state_->requested[path_].insert(out.begin(), out.end());
  return out;
}

std::size_t Node::size() const {
  if (yaml_.IsNull()) return 0;
  if (!yaml_.IsMap() && !yaml_.IsSequence()) fail(cat("expected a map or a sequence, got ", describe(yaml_)));
  return yaml_.size();
}

void Node::finish() const { check_unused(*state_, yaml_, path_, false); }

void Node::parse(bool& out) const {
  const std::string& t = plain_scalar(*this, yaml_, "a boolean (true or false)");
  if (t == "true" || t == "True" || t == "TRUE") out = true;
  else if (t == "false" || t == "False" || t == "FALSE") out = false;
  else fail(cat("expected a boolean (true or false), got ", quote(t)));
}

void Node::parse(int& out) const { parse_integer(*this, yaml_, out); }
void Node::parse(std::int64_t& out) const { parse_integer(*this, yaml_, out); }
void Node::parse(std::uint64_t& out) const { parse_integer(*this, yaml_, out); }

void Node::parse(double& out) const {
  const std::string& text = plain_scalar(*this, yaml_, "a number");
  std::string_view s = strip_plus(text);
  auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), out);
  if (ec == std::errc() && ptr == s.data() + s.size() && std::isfinite(out)) return;
  if (ec == std::errc::result_out_of_range) fail(cat("number out of range, got ", quote(text)));
  std::string lower = text;
  std::transform(lower.begin(), lower.end(), lower.begin(), [](unsigned char c) { return std::tolower(c); });
  if (lower.find("inf") != std::string::npos || lower.find("nan") != std::string::npos)
    fail(cat("expected a finite number, got ", quote(text)));
  fail(cat("expected a number, got ", quote(text)));
}

void Node::parse(std::string& out) const {
  if (!yaml_.IsScalar()) fail(cat("expected a string, got ", describe(yaml_)));
  out = yaml_.Scalar();
}

template <Number T>
T Node::get_in_range(std::string_view key, T lo, T hi) const {
  Node n = at(key);
  T v = n.as<T>();
  if (!(v >= lo && v <= hi))
    n.fail(cat("expected a value in [", num(lo), ", ", num(hi), "], got ", n.yaml_.Scalar()));
  return v;
}
template int Node::get_in_range<int>(std::string_view, int, int) const;
template std::int64_t Node::get_in_range<std::int64_t>(std::string_view, std::int64_t, std::int64_t) const;
template std::uint64_t Node::get_in_range<std::uint64_t>(std::string_view, std::uint64_t,
                                                         std::uint64_t) const;
template double Node::get_in_range<double>(std::string_view, double, double) const;

double Node::get_positive(std::string_view key) const {
  Node n = at(key);
  double v = n.as<double>();
  if (!(v > 0)) n.fail(cat("expected a positive number, got ", n.yaml_.Scalar()));
  return v;
}

std::string Node::get_enum(std::string_view key, std::initializer_list<std::string_view> allowed) const {
  Node n = at(key);
  std::string v = n.as<std::string>();
  if (std::find(allowed.begin(), allowed.end(), v) != allowed.end()) return v;
  std::string list;
  for (std::string_view a : allowed) list += cat(list.empty() ? "" : ", ", a);
  n.fail(cat("expected one of [", list, "], got ", quote(v)));
}

std::string Node::get_enum(std::string_view key, std::initializer_list<std::string_view> allowed,
                           std::string_view default_value) const {
  return has(key) ? get_enum(key, allowed) : std::string(default_value);
}

// ------------------------------------------------------------------------------------------ Document

Node Document::root() const { return Node(state_, state_->root, "", YAML::Mark::null_mark()); }

const std::string& Document::source() const { return state_->source; }

std::string Document::dump() const { return YAML::Dump(state_->root); }

void Document::check_all_used() const { check_unused(*state_, state_->root, "", true); }

void Document::set(std::string_view dotted_path, std::string_view yaml_value) {
  const std::string path(dotted_path);
  auto fail = [&](std::string_view message) -> void {
    throw ConfigError(cat(state_->source, ": ", path, ": ", message));
  };

  // Parse "a.b[2].c" into steps: key a, key b, index 2, key c.
  struct Step {
    std::string key;
    std::optional<std::size_t> index;
  };
  std::vector<Step> steps;
  for (std::size_t i = 0; i < path.size() || steps.empty();) {
    std::size_t end = std::min(path.find_first_of(".[", i), path.size());
    if (end == i) fail("invalid override path");
    steps.push_back({path.substr(i, end - i), std::nullopt});
    for (i = end; i < path.size() && path[i] == '[';) {
      std::size_t close = path.find(']', i);
      std::size_t index = 0;
      auto [ptr, ec] = std::from_chars(path.data() + i + 1, path.data() + std::min(close, path.size()), index);
      if (close == std::string::npos || close == i + 1 || ec != std::errc() || ptr != path.data() + close)
        fail("invalid override path");
      steps.push_back({"", index});
      i = close + 1;
    }
    if (i < path.size() && (path[i] != '.' || ++i == path.size())) fail("invalid override path");
  }

  YAML::Node value;
  try {
    value = YAML::Load(std::string(yaml_value));
  } catch (const YAML::Exception& e) {
    fail(cat("invalid override value ", quote(yaml_value), ": ", e.msg));
  }
  if (value.IsNull()) value = YAML::Node(YAML::NodeType::Null);
  state_->overrides.push_back(path);
  validate(*state_, value, path);

  YAML::Node cur = state_->root;  // handle into the tree; rebind with reset(), never operator=
  std::string walked;
  for (std::size_t k = 0; k < steps.size(); ++k) {
    const Step& step = steps[k];
    const bool last = k + 1 == steps.size();
    if (step.index) {
      if (!cur.IsSequence() || *step.index >= cur.size())
        fail(cat("cannot override: ", quote(walked), " has no element [", num(*step.index), "]"));
      if (last) cur[*step.index] = value;
      else cur.reset(cur[*step.index]);
      walked += cat("[", num(*step.index), "]");
    } else {
      if (!cur.IsDefined() || cur.IsNull()) cur = YAML::Node(YAML::NodeType::Map);  // creates the map in place
      if (!cur.IsMap())
        fail(walked.empty() ? "cannot override: the document root is not a map"
                            : cat("cannot override: ", quote(walked), " is not a map"));
      if (last) cur[step.key] = value;
      else cur.reset(cur[step.key]);
      walked = join(walked, step.key);
    }
  }
}

void Document::apply_override(std::string_view assignment) {
  std::size_t eq = assignment.find('=');
  if (eq == std::string_view::npos)
    throw ConfigError(cat(state_->source, ": invalid override ", quote(assignment), " (expected key=value)"));
  set(assignment.substr(0, eq), assignment.substr(eq + 1));
}

// ------------------------------------------------------------------------------------------- loading

Document load_string(std::string_view yaml, std::string source) {
  auto st = std::make_shared<detail::State>();
  st->source = std::move(source);
  try {
    st->root = YAML::Load(std::string(yaml));
  } catch (const YAML::Exception& e) {
    throw ConfigError(cat(st->source, ": YAML syntax error: ", e.msg, location(e.mark)));
  }
  if (st->root.IsNull()) st->root = YAML::Node(YAML::NodeType::Map);  // empty document = empty map
  validate(*st, st->root, "");
  return Document(st);
}

Document load_file(const std::filesystem::path& path) {
  const std::string name = path.string();
  if (std::filesystem::is_directory(path)) throw ConfigError(cat(name, ": cannot open file: is a directory"));
  std::ifstream in(path, std::ios::binary);
  if (!in) throw ConfigError(cat(name, ": cannot open file: ", std::strerror(errno)));
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) throw ConfigError(cat(name, ": cannot read file"));
  return load_string(text, name);
}

}  // namespace hjarl::config
