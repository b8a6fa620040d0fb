#pragma once
// Conversions between the service's wire types and hjarl_hj's, shared by the service and its client.
#include <cstdint>
#include <string>

#include "hjarl/hj/value_function.hpp"
#include "hjarl/msg/ValueFunctionCatalog.h"

namespace hjarl::service {

// Catalog entry of a loaded value function (metadata_json is its whole sidecar).
msg::ValueFunctionEntry catalog_entry(const hj::ValueFunction& vf);
// Grid and metadata back from an entry; throws hj::ValueFunctionFileError naming what is malformed.
hj::Grid grid_of(const msg::ValueFunctionEntry& entry);
hj::ValueFunctionInfo info_of(const msg::ValueFunctionEntry& entry);
// Bytes of the float32 values (what a snapshot downloads).
std::uint64_t value_bytes(const msg::ValueFunctionEntry& entry);

}  // namespace hjarl::service
