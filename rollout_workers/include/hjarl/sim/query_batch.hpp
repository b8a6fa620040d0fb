#pragma once
// One value function's queries of N environments gathered into one ValueFunctionSource::query per step: what
// makes a remote source (the solver service over DDS) cost one round trip per step instead of N.
//
// The environments' disturbance sources stay as they are (each asks its value function for one state); each is
// given the view of its slot instead of the source. Before a step the caller sets every slot's state (the
// state the slot's source is about to ask for) and calls run(): one query for all slots. A view then answers a
// query from the batch when it asks exactly (bit for bit) the slot's state with the batch's options, and
// passes any other query on to the source (counted as a miss), so a wrong prediction costs time, never a
// different answer. Batched and single answers are the same numbers: a source answers each state of a batch
// independently (LocalValueFunction interpolates state by state; the service's batches are bit-identical).
//
// Call order per step: set_state(i, x_i) for the slots that will ask (all, or those whose source uses this value
// function now), run() (one query for the slots set since the last run; none: no query), then the environments
// step. Allocates nothing after construction (every buffer is sized for all slots).
#include <cstdint>
#include <memory>
#include <span>
#include <vector>

#include "hjarl/hj/value_function_source.hpp"

namespace hjarl::sim {

class QueryBatch {
 public:
  QueryBatch(std::shared_ptr<hj::ValueFunctionSource> source, int slots, hj::ValueQueryOptions options = {});
  ~QueryBatch();
  QueryBatch(const QueryBatch&) = delete;
  QueryBatch& operator=(const QueryBatch&) = delete;

  int slots() const { return slots_; }
  int state_dim() const { return dim_; }
  const hj::ValueQueryOptions& options() const { return options_; }
  // Replaces the options of the next run() (and of the answers it gives).
  void set_options(const hj::ValueQueryOptions& options) { options_ = options; }
  // The slot's state for the next run(): the first state_dim() entries of `state`.
  void set_state(int slot, std::span<const double> state);
  // One query for every slot. Throws hj::ValueQueryError as the source does.
  void run();
  // What slot `slot`'s disturbance source should hold instead of the source (lives as long as the batch).
  hj::ValueFunctionSource& view(int slot);

  std::int64_t source_queries() const { return source_queries_; }  // queries sent to the source, batches and misses
  std::int64_t hits() const { return hits_; }
  std::int64_t misses() const { return misses_; }

 private:
  class View;
  bool answer(int slot, std::span<const double> state, const hj::ValueQueryOptions& options, hj::ValueQueryResult& out);
  void forward(std::span<const double> state, const hj::ValueQueryOptions& options, hj::ValueQueryResult& out);

  std::shared_ptr<hj::ValueFunctionSource> source_;
  int slots_, dim_;
  hj::ValueQueryOptions options_;
  std::vector<double> pending_;          // slots x dim, by slot: set for the next run()
  std::vector<std::uint8_t> is_set_;     // per slot: set since the last run()
  std::vector<int> set_order_;           // the slots set since the last run(), in order (capacity: slots)
  std::vector<double> batch_;            // rows x dim: the states of the last run(), compact
  std::vector<int> row_of_;              // per slot: its row in the last run(), or -1
  hj::ValueQueryResult result_;
  std::vector<std::unique_ptr<View>> views_;
  std::int64_t source_queries_ = 0, hits_ = 0, misses_ = 0;
};

}  // namespace hjarl::sim
