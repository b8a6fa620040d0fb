# hjarl_run_logs: a run's statistics as CSV and TensorBoard event files.
add_library(hjarl_run_logs src/run_logs.cpp)
target_include_directories(hjarl_run_logs PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(hjarl_run_logs PUBLIC hjarl_rl PRIVATE spdlog::spdlog hjarl_options)
