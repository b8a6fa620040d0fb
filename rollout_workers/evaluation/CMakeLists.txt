# hjarl_eval: how good a policy is, as evidence a person looks at: capture maps and critic maps of the SIG game
# against the HJ reach-avoid set (OpenCV figures), and episode statistics under the paper's evaluation
# disturbances (JSON numbers); its command line (cli.hpp) is `hjarl eval`, and `hjarl-eval` is an alias of it.
file(GLOB HJARL_EVAL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(hjarl_eval ${HJARL_EVAL_SOURCES})
target_include_directories(hjarl_eval PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# OpenCV is public only so that tests (and callers) can read the figures back pixel by pixel.
target_include_directories(hjarl_eval SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
target_link_libraries(hjarl_eval PUBLIC hjarl_sim hjarl_nn hjarl_rl hjarl_hj_plot nlohmann_json::nlohmann_json
  CLI11::CLI11 ${OpenCV_LIBS})

add_executable(hjarl-eval app/main.cpp)
target_link_libraries(hjarl-eval PRIVATE hjarl_eval CLI11::CLI11)
