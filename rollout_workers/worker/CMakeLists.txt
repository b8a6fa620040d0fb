# hjarl_worker: the rollout worker's loop (weights in, experience out over hjarl_rl's channels), the deterministic
# evaluation, the policy export and the all-in-one training run of `hjarl train`. No DDS: the lead's hjarl_dds
# implements the same channels for hjarl-worker and hjarl-learner.
file(GLOB HJARL_WORKER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(hjarl_worker ${HJARL_WORKER_SOURCES})
target_include_directories(hjarl_worker PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(hjarl_worker PUBLIC hjarl_sim hjarl_rl hjarl_common Threads::Threads
  PRIVATE hjarl_run_logs nlohmann_json::nlohmann_json spdlog::spdlog)
