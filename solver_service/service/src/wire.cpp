#include "hjarl/service/wire.hpp"

#include "hjarl/common/sha256.hpp"
#include "hjarl/hj/value_function_file.hpp"

namespace hjarl::service {

msg::ValueFunctionEntry catalog_entry(const hj::ValueFunction& vf) {
  msg::ValueFunctionEntry e;
  e.name(vf.info.name);
  e.system(vf.info.system);
  e.mode(vf.info.mode);
  e.horizon(vf.info.horizon);
  e.has_level(vf.info.level.has_value());
  e.level(vf.info.level.value_or(0.0));
  for (int d = 0; d < vf.grid.ndim(); ++d) {
    msg::GridAxis axis;
    axis.lo(vf.grid.lo(d));
    axis.hi(vf.grid.hi(d));
    axis.points(static_cast<std::uint32_t>(vf.grid.points(d)));
    axis.periodic(vf.grid.periodic(d));
    e.axes().push_back(axis);
  }
  e.problem_hash(vf.info.problem_hash);
  e.values_sha256(sha256_hex(vf.values.data(), vf.values.size() * sizeof(float)));
  e.value_bytes(vf.values.size() * sizeof(float));
  auto sidecar = hj::to_json(vf.info, vf.grid);
  sidecar["values_sha256"] = e.values_sha256();
  e.metadata_json(sidecar.dump());
  return e;
}

hj::Grid grid_of(const msg::ValueFunctionEntry& entry) {
  nlohmann::json sidecar;
  try {
    sidecar = nlohmann::json::parse(entry.metadata_json());
  } catch (const nlohmann::json::exception& e) {
    throw hj::ValueFunctionFileError("catalog entry " + entry.name() + ": metadata is not JSON: " + e.what());
  }
  if (!sidecar.contains("grid")) throw hj::ValueFunctionFileError("catalog entry " + entry.name() + ": no grid");
  return hj::grid_from_json(sidecar["grid"]);
}

hj::ValueFunctionInfo info_of(const msg::ValueFunctionEntry& entry) {
  try {
    return hj::info_from_json(nlohmann::json::parse(entry.metadata_json()));
  } catch (const nlohmann::json::exception& e) {
    throw hj::ValueFunctionFileError("catalog entry " + entry.name() + ": metadata is not JSON: " + e.what());
  }
}

std::uint64_t value_bytes(const msg::ValueFunctionEntry& entry) { return entry.value_bytes(); }

}  // namespace hjarl::service
