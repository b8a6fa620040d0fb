#include "solver_commands.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iostream>
#include <sstream>

#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include "hjarl/common/config.hpp"
#include "hjarl/hj/interpolation.hpp"
#include "hjarl/hj/plot.hpp"
#include "hjarl/hj/solve_config.hpp"
#include "hjarl/hj/value_function_file.hpp"
#include "hjarl/hj/value_function_source.hpp"
#include "hjarl/service/value_function_client.hpp"

namespace hjarl::solver_app {
namespace {

std::string format_duration(double seconds) {
  char buf[32];
  if (seconds < 120) std::snprintf(buf, sizeof buf, "%.0f s", seconds);
  else if (seconds < 7200) std::snprintf(buf, sizeof buf, "%.1f min", seconds / 60);
  else std::snprintf(buf, sizeof buf, "%.1f h", seconds / 3600);
  return buf;
}

// One JSON object per state: value, gradient, in_bounds and, when asked, the optimal control and the
// worst-case disturbance. The same for a file and for the service: both are a ValueFunctionSource.
std::vector<nlohmann::json> query_json(hj::ValueFunctionSource& source, const std::vector<double>& states,
                                       bool with_inputs) {
  hj::ValueQueryOptions options;
  options.optimal_control = options.worst_disturbance = with_inputs;
  hj::ValueQueryResult r;
  source.query(states, options, r);
  const int nd = r.state_dim;
  std::vector<nlohmann::json> out;
  for (std::int64_t i = 0; i < r.count(); ++i) {
    nlohmann::json j;
    j["value"] = r.values[i];
    j["gradient"] = std::vector<float>(r.gradients.begin() + i * nd, r.gradients.begin() + (i + 1) * nd);
    j["in_bounds"] = r.in_bounds[i] != 0;
    if (with_inputs) {
      j["optimal_control"] = std::vector<float>(r.optimal_controls.begin() + i * r.control_dim,
                                                r.optimal_controls.begin() + (i + 1) * r.control_dim);
      j["worst_disturbance"] = std::vector<float>(r.worst_disturbances.begin() + i * r.disturbance_dim,
                                                  r.worst_disturbances.begin() + (i + 1) * r.disturbance_dim);
    }
    out.push_back(std::move(j));
  }
  return out;
}

}  // namespace

int g_exit_code = 0;

int exit_code() { return g_exit_code; }

// Runs a command body, turning every error into a one-line message and exit code 1.
void guarded(const std::function<void()>& body) {
  try {
    body();
  } catch (const std::exception& e) {
    spdlog::error("{}", e.what());
    g_exit_code = 1;
  }
}

std::vector<double> parse_numbers(const std::string& text, const std::string& what) {
  std::vector<double> out;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    std::size_t used = 0;
    double v = 0;
    try {
      v = std::stod(item, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    while (used < item.size() && std::isspace(static_cast<unsigned char>(item[used]))) ++used;
    if (item.empty() || used != item.size())
      throw std::invalid_argument(what + ": \"" + item + "\" is not a number");
    out.push_back(v);
  }
  return out;
}



void add_solve_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("solve", "Solve every value function a config lists (reusing solved ones)");
  auto config = std::make_shared<std::string>();
  auto out = std::make_shared<std::string>();
  auto overrides = std::make_shared<std::vector<std::string>>();
  auto only = std::make_shared<std::vector<std::string>>();
  auto force = std::make_shared<bool>(false);
  cmd->add_option("--config,-c", *config, "YAML config (configs/*.yaml)")->required();
  cmd->add_option("--out,-o", *out, "Output folder (overrides output_dir)");
  cmd->add_option("--set", *overrides, "Override a config key, e.g. --set value_functions[0].time.horizon=1.0");
  cmd->add_option("--only", *only, "Solve only these value functions (by name)");
  cmd->add_flag("--force", *force, "Solve again even when a file with the same problem hash exists");
  cmd->callback([=] {
    guarded([&] {
      auto doc = config::load_file(*config);
      for (const auto& o : *overrides) doc.apply_override(o);
      auto cfg = hj::read_solve_config(doc);
      const std::filesystem::path dir = out->empty() ? cfg.output_dir : std::filesystem::path(*out);
      std::filesystem::create_directories(dir);
      for (const auto& name : *only) {
        bool found = false;
        for (const auto& spec : cfg.value_functions) found |= spec.name == name;
        if (!found) throw std::invalid_argument("--only " + name + ": no such value function in " + *config);
      }
      for (const auto& spec : cfg.value_functions) {
        if (!only->empty() && std::find(only->begin(), only->end(), spec.name) == only->end()) continue;
        spdlog::info("{}: {} ({} on {}, {} + {}, horizon {} s, {:.0f} MiB)", spec.name, spec.system->name(),
                     hj::to_string(spec.mode), spec.grid.describe(), hj::to_string(spec.solver.spatial_scheme),
                     hj::to_string(spec.solver.time_integrator), spec.time.horizon, spec.memory_bytes() / 1048576.0);
        auto last_report = std::chrono::steady_clock::now();
        const auto progress = [&](const hj::SolveProgress& p) {
          const auto now = std::chrono::steady_clock::now();
          if (now - last_report < std::chrono::seconds(2) && p.time < p.horizon) return;
          last_report = now;
          const double eta = p.time > 0 ? p.elapsed * (p.horizon - p.time) / p.time : 0.0;
          spdlog::info("{}: step {:5d}  t = {:.3f} / {:.3f} s  max|dV| = {:.3e}  elapsed {}  ETA {}", spec.name,
                       p.step, p.time, p.horizon, p.max_change, format_duration(p.elapsed), format_duration(eta));
        };
        const auto notice = [&](const std::string& why) { spdlog::warn("{}: {}", spec.name, why); };
        const auto outcome = hj::solve_or_reuse(spec, dir, *force, progress, notice);
        if (outcome.reused) spdlog::info("{}: reusing {} (same problem hash)", spec.name, outcome.file.string());
        nlohmann::json line;
        line["name"] = spec.name;
        line["grid"] = spec.grid.shape();
        line["seconds"] = outcome.info.seconds;
        line["steps"] = outcome.info.steps;
        line["node_updates_per_s"] = hj::node_updates_per_second(spec.grid, outcome.info);
        line["converged"] = outcome.info.converged;
        line["reused"] = outcome.reused;
        line["file"] = outcome.file.string();
        std::cout << line.dump() << std::endl;
      }
    });
  });
}

void add_query_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("query", "Interpolated value and gradient of a value function at states");
  auto file = std::make_shared<std::string>();
  auto remote = std::make_shared<std::string>();
  auto state = std::make_shared<std::string>();
  auto csv = std::make_shared<std::string>();
  auto inputs = std::make_shared<bool>(false);
  auto dds_options = std::make_shared<DdsCliOptions>();
  cmd->add_option("file", *file, "Value function (.npy, .json or stem)");
  cmd->add_option("--remote", *remote, "Ask the value-function service (hjarl-solver serve) for this value function");
  cmd->add_option("--state", *state, "Comma-separated state, e.g. 0.1,0.2,-0.3,0.4");
  cmd->add_option("--states-csv", *csv, "CSV file with one state per line (a batch)");
  cmd->add_flag("--inputs", *inputs, "Also print the optimal control and the worst-case disturbance");
  add_dds_options(*cmd, *dds_options);
  cmd->callback([=] {
    guarded([&] {
      if (state->empty() == csv->empty()) throw std::invalid_argument("query: give exactly one of --state and --states-csv");
      if (file->empty() == remote->empty()) throw std::invalid_argument("query: give exactly one of a file and --remote NAME");
      // Every state is read and checked first, so a bad line is reported before anything is asked.
      std::vector<double> states;
      int ndim = -1;
      auto add_state = [&](const std::vector<double>& x, const std::string& where) {
        try {
          if (ndim < 0) ndim = static_cast<int>(x.size());
          hj::check_state(x, ndim);
        } catch (const std::exception& e) {
          throw std::invalid_argument(where + ": " + e.what());
        }
        states.insert(states.end(), x.begin(), x.end());
      };
      if (!state->empty()) {
        add_state(parse_numbers(*state, "--state"), "--state");
      } else {
        std::ifstream in(*csv);
        if (!in) throw std::invalid_argument("--states-csv: cannot open " + *csv);
        std::string line;
        int number = 0;
        while (std::getline(in, line)) {
          ++number;
          if (line.empty() || line[0] == '#') continue;
          const std::string where = *csv + ":" + std::to_string(number);
          std::vector<double> x;
          try {
            x = parse_numbers(line, "state");
          } catch (const std::exception& e) {
            throw std::invalid_argument(where + ": " + e.what());
          }
          add_state(x, where);
        }
        if (states.empty()) throw std::invalid_argument("--states-csv: " + *csv + " holds no states");
      }
      std::unique_ptr<dds::Participant> participant;
      std::unique_ptr<hj::ValueFunctionSource> source;
      if (!remote->empty()) {
        participant = make_participant(*dds_options, "hjarl-query");
        service::ClientOptions client_options;
        client_options.mode = service::AccessMode::remote;
        client_options.timeout = std::chrono::milliseconds(static_cast<int>(dds_options->timeout_seconds * 1000));
        service::ValueFunctionClient client(participant.get(), client_options);
        source = client.open(*remote);
      } else {
        source = std::make_unique<hj::LocalValueFunction>(hj::load_value_function(*file));
      }
      if (ndim != source->state_dim())
        throw std::invalid_argument((state->empty() ? *csv : std::string("--state")) + ": states have " +
                                    std::to_string(ndim) + " entries, the value function has " +
                                    std::to_string(source->state_dim()) + " dimensions");
      for (std::size_t begin = 0; begin < states.size();) {
        const std::size_t n = std::min(states.size() - begin, static_cast<std::size_t>(hj::kMaxQueryBatch) * ndim);
        for (const auto& j : query_json(*source, std::vector<double>(states.begin() + begin, states.begin() + begin + n),
                                        *inputs))
          std::cout << j.dump() << "\n";
        begin += n;
      }
      std::cout.flush();
    });
  });
}

void add_plot_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("plot", "A 2D slice of a value function as a colour map with its zero level");
  auto file = std::make_shared<std::string>();
  auto dims = std::make_shared<std::string>("0,1");
  auto at = std::make_shared<std::string>();
  auto out = std::make_shared<std::string>();
  auto level = std::make_shared<double>(0.0);
  auto slice_index = std::make_shared<int>(-1);
  cmd->add_option("file", *file, "Value function (.npy, .json or stem)")->required();
  cmd->add_option("--dims", *dims, "The two dimensions shown, x then y (default 0,1)");
  cmd->add_option("--slice,--at", *at, "A value for every dimension (those shown are ignored); default: grid centre");
  cmd->add_option("--out,-o", *out, "PNG file")->required();
  cmd->add_option("--level", *level, "Level drawn as a contour (default 0)");
  cmd->add_option("--time-slice", *slice_index, "Plot saved time slice K instead of the final values");
  cmd->callback([=] {
    guarded([&] {
      const auto vf = hj::load_value_function(*file, {.load_slices = *slice_index >= 0});
      const auto d = parse_numbers(*dims, "--dims");
      if (d.size() != 2) throw std::invalid_argument("--dims: expected two dimensions, e.g. 0,1");
      hj::SliceSpec spec;
      spec.x_dim = static_cast<int>(d[0]);
      spec.y_dim = static_cast<int>(d[1]);
      if (!at->empty()) spec.fixed = parse_numbers(*at, "--slice");
      const auto system = hj::system_of(vf.info);
      hj::PlotOptions opt;
      opt.axis_names = system->state_names();
      opt.level = *level;
      opt.colorbar_label = "V";
      opt.title = vf.info.name + " (" + vf.info.mode + ", horizon " + std::to_string(vf.info.horizon).substr(0, 5) + " s)";
      const std::vector<float>* values = &vf.values;
      if (*slice_index >= 0) {
        if (*slice_index >= static_cast<int>(vf.slices.size()))
          throw std::invalid_argument("--time-slice " + std::to_string(*slice_index) + ": the file has " +
                                      std::to_string(vf.slices.size()) + " slices");
        values = &vf.slices[*slice_index];
        opt.title = vf.info.name + " at t = " + std::to_string(vf.info.slice_times[*slice_index]).substr(0, 5) + " s";
      }
      hj::plot_slice(vf.grid, *values, spec, opt, *out);
      spdlog::info("wrote {}", *out);
    });
  });
}

void add_info_command(CLI::App& app) {
  auto* cmd = app.add_subcommand("info", "Print a value function's metadata (after checking the file)");
  auto file = std::make_shared<std::string>();
  cmd->add_option("file", *file, "Value function (.npy, .json or stem)")->required();
  cmd->callback([=] {
    guarded([&] {
      const auto vf = hj::load_value_function(*file);
      auto j = hj::to_json(vf.info, vf.grid);
      float lo = INFINITY, hi = -INFINITY;
      std::int64_t negative = 0;
      for (float v : vf.values) {
        lo = std::min(lo, v);
        hi = std::max(hi, v);
        negative += v < 0;
      }
      j["value_min"] = lo;
      j["value_max"] = hi;
      j["fraction_negative"] = double(negative) / vf.values.size();
      std::cout << j.dump(2) << std::endl;
    });
  });
}

}  // namespace hjarl::solver_app
