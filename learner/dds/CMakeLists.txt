# hjarl_channels_dds: the training channels (hjarl/rl/channels.hpp) over DDS, for multi-process training.
add_library(hjarl_channels_dds src/dds_channels.cpp)
target_include_directories(hjarl_channels_dds PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(hjarl_channels_dds PUBLIC hjarl_rl hjarl_dds PRIVATE hjarl_options)

add_executable(hjarl-monitor monitor_main.cpp)
target_link_libraries(hjarl-monitor PRIVATE hjarl_channels_dds CLI11::CLI11 spdlog::spdlog nlohmann_json::nlohmann_json hjarl_options)

# The multi-process learner (the workers' executable is rollout_workers/app: hjarl-worker).
add_executable(hjarl-learner learner_main.cpp)
target_link_libraries(hjarl-learner PRIVATE hjarl_channels_dds hjarl_worker hjarl_run_logs CLI11::CLI11 spdlog::spdlog hjarl_options)
