#include "hjarl/sim/query_batch.hpp"

#include <algorithm>
#include <cstring>
#include <stdexcept>
#include <string>

namespace hjarl::sim {

class QueryBatch::View final : public hj::ValueFunctionSource {
 public:
  View(QueryBatch& batch, int slot) : batch_(batch), slot_(slot) {}
  const hj::ValueFunctionInfo& info() const override { return batch_.source_->info(); }
  const hj::Grid& grid() const override { return batch_.source_->grid(); }
  void query(std::span<const double> states, const hj::ValueQueryOptions& options, hj::ValueQueryResult& out) override {
    if (!batch_.answer(slot_, states, options, out)) batch_.forward(states, options, out);
  }

 private:
  QueryBatch& batch_;
  int slot_;
};

QueryBatch::QueryBatch(std::shared_ptr<hj::ValueFunctionSource> source, int slots, hj::ValueQueryOptions options)
    : source_(std::move(source)), slots_(slots), options_(options) {
  if (!source_) throw std::invalid_argument("QueryBatch: no value-function source");
  if (slots < 1 || slots > hj::kMaxQueryBatch)
    throw std::invalid_argument("QueryBatch: slots must be in [1, " + std::to_string(hj::kMaxQueryBatch) + "], got " +
                                std::to_string(slots));
  dim_ = source_->state_dim();
  states_.assign(static_cast<std::size_t>(slots) * dim_, 0.0);
  pending_ = states_;
  for (int i = 0; i < slots; ++i) views_.push_back(std::make_unique<View>(*this, i));
}

QueryBatch::~QueryBatch() = default;

void QueryBatch::set_state(int slot, std::span<const double> state) {
  if (slot < 0 || slot >= slots_ || static_cast<int>(state.size()) < dim_)
    throw std::invalid_argument("QueryBatch::set_state: slot " + std::to_string(slot) + " of " + std::to_string(slots_) +
                                " with " + std::to_string(state.size()) + " entries (need " + std::to_string(dim_) + ")");
  std::copy_n(state.begin(), dim_, pending_.begin() + static_cast<std::ptrdiff_t>(slot) * dim_);
}

void QueryBatch::run() {
  ran_ = false;  // a throwing query leaves no stale answers behind
  source_->query(pending_, options_, result_);
  ++source_queries_;
  states_.swap(pending_);
  // pending_ now holds the previous states; set_state overwrites every slot before the next run().
  ran_ = true;
}

hj::ValueFunctionSource& QueryBatch::view(int slot) {
  if (slot < 0 || slot >= slots_)
    throw std::invalid_argument("QueryBatch::view: slot " + std::to_string(slot) + " of " + std::to_string(slots_));
  return *views_[slot];
}

bool QueryBatch::answer(int slot, std::span<const double> state, const hj::ValueQueryOptions& options,
                        hj::ValueQueryResult& out) {
  if (!ran_ || static_cast<int>(state.size()) != dim_ || options.optimal_control != options_.optimal_control ||
      options.worst_disturbance != options_.worst_disturbance || options.level != options_.level)
    return false;
  const double* mine = states_.data() + static_cast<std::ptrdiff_t>(slot) * dim_;
  // Bitwise: the same bits are the same question (and -0.0 vs 0.0 is conservatively a miss).
  if (std::memcmp(mine, state.data(), sizeof(double) * dim_) != 0) return false;
  ++hits_;
  const auto copy_row = [slot](const auto& from, auto& to, int stride) {
    to.resize(stride);
    std::copy_n(from.begin() + static_cast<std::ptrdiff_t>(slot) * stride, stride, to.begin());
  };
  out.state_dim = result_.state_dim;
  out.control_dim = result_.control_dim;
  out.disturbance_dim = result_.disturbance_dim;
  copy_row(result_.values, out.values, 1);
  copy_row(result_.gradients, out.gradients, result_.state_dim);
  copy_row(result_.in_bounds, out.in_bounds, 1);
  copy_row(result_.optimal_controls, out.optimal_controls, options_.optimal_control ? result_.control_dim : 0);
  copy_row(result_.worst_disturbances, out.worst_disturbances,
           options_.worst_disturbance ? result_.disturbance_dim : 0);
  return true;
}

void QueryBatch::forward(std::span<const double> state, const hj::ValueQueryOptions& options, hj::ValueQueryResult& out) {
  ++misses_;
  ++source_queries_;
  source_->query(state, options, out);
}

}  // namespace hjarl::sim
