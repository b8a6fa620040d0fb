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
  const auto n = static_cast<std::size_t>(slots), nd = n * static_cast<std::size_t>(dim_);
  pending_.assign(nd, 0.0);
  is_set_.assign(n, 0);
  set_order_.reserve(n);
  batch_.reserve(nd);
  row_of_.assign(n, -1);
  // The source resizes these to each batch's size; reserving the largest batch keeps every run allocation-free
  // (input and disturbance dimensions are at most the state dimension for every system here; 8 is a margin).
  const std::size_t wide = n * static_cast<std::size_t>(std::max(dim_, 8));
  result_.values.reserve(n);
  result_.gradients.reserve(nd);
  result_.in_bounds.reserve(n);
  result_.optimal_controls.reserve(wide);
  result_.worst_disturbances.reserve(wide);
  for (int i = 0; i < slots; ++i) views_.push_back(std::make_unique<View>(*this, i));
}

QueryBatch::~QueryBatch() = default;

void QueryBatch::set_state(int slot, std::span<const double> state) {
  if (slot < 0 || slot >= slots_ || static_cast<int>(state.size()) < dim_)
    throw std::invalid_argument("QueryBatch::set_state: slot " + std::to_string(slot) + " of " + std::to_string(slots_) +
                                " with " + std::to_string(state.size()) + " entries (need " + std::to_string(dim_) + ")");
  std::copy_n(state.begin(), dim_, pending_.begin() + static_cast<std::ptrdiff_t>(slot) * dim_);
  if (!is_set_[slot]) {
    is_set_[slot] = 1;
    set_order_.push_back(slot);
  }
}

void QueryBatch::run() {
  std::fill(row_of_.begin(), row_of_.end(), -1);  // a throwing query leaves no stale answers behind
  batch_.resize(set_order_.size() * static_cast<std::size_t>(dim_));
  for (std::size_t r = 0; r < set_order_.size(); ++r)
    std::copy_n(pending_.begin() + static_cast<std::ptrdiff_t>(set_order_[r]) * dim_, dim_,
                batch_.begin() + static_cast<std::ptrdiff_t>(r) * dim_);
  for (const int slot : set_order_) is_set_[slot] = 0;
  if (set_order_.empty()) return;
  source_->query(batch_, options_, result_);
  ++source_queries_;
  for (std::size_t r = 0; r < set_order_.size(); ++r) row_of_[set_order_[r]] = static_cast<int>(r);
  set_order_.clear();
}

hj::ValueFunctionSource& QueryBatch::view(int slot) {
  if (slot < 0 || slot >= slots_)
    throw std::invalid_argument("QueryBatch::view: slot " + std::to_string(slot) + " of " + std::to_string(slots_));
  return *views_[slot];
}

bool QueryBatch::answer(int slot, std::span<const double> state, const hj::ValueQueryOptions& options,
                        hj::ValueQueryResult& out) {
  const int row = row_of_[slot];
  if (row < 0 || static_cast<int>(state.size()) != dim_ || options.optimal_control != options_.optimal_control ||
      options.worst_disturbance != options_.worst_disturbance || options.level != options_.level)
    return false;
  const double* mine = batch_.data() + static_cast<std::ptrdiff_t>(row) * dim_;
  // Bitwise: the same bits are the same question (and -0.0 vs 0.0 is conservatively a miss).
  if (std::memcmp(mine, state.data(), sizeof(double) * dim_) != 0) return false;
  ++hits_;
  const auto copy_row = [row](const auto& from, auto& to, int stride) {
    to.resize(stride);
    std::copy_n(from.begin() + static_cast<std::ptrdiff_t>(row) * stride, stride, to.begin());
  };
  out.state_dim = result_.state_dim;
  out.control_dim = result_.control_dim;
  out.disturbance_dim = result_.disturbance_dim;
  copy_row(result_.values, out.values, 1);
  copy_row(result_.gradients, out.gradients, result_.state_dim);
  copy_row(result_.in_bounds, out.in_bounds, 1);
  copy_row(result_.optimal_controls, out.optimal_controls, result_.control_dim);
  copy_row(result_.worst_disturbances, out.worst_disturbances, result_.disturbance_dim);
  return true;
}

void QueryBatch::forward(std::span<const double> state, const hj::ValueQueryOptions& options, hj::ValueQueryResult& out) {
  ++misses_;
  ++source_queries_;
  source_->query(state, options, out);
}

}  // namespace hjarl::sim
