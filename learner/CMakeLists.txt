# hjarl_nn: MLPs, the diagonal Gaussian policy with its value head, Adam, gradient clipping, orthogonal
# initialisation and the parameter byte format. Eigen only: no DDS, no I/O beyond byte buffers.
find_package(Eigen3 REQUIRED NO_MODULE)
file(GLOB HJARL_NN_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/nn/*.cpp)
add_library(hjarl_nn ${HJARL_NN_SOURCES})
target_include_directories(hjarl_nn PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(hjarl_nn PUBLIC hjarl_options Eigen3::Eigen)
# The networks are small (64-wide) and the workers already run one process or thread per core: Eigen's
# OpenMP-parallel GEMM (switched on in any translation unit that also sees -fopenmp, as hjarl_hj's users do)
# would only add barriers, and a TU-dependent choice would make the same template differ between TUs.
target_compile_definitions(hjarl_nn PUBLIC EIGEN_DONT_PARALLELIZE)

# hjarl_rl: PPO, GAE, running normalisers, the learner and the channels it talks through (no DDS: the lead's
# hjarl_dds implements the same interfaces).
file(GLOB HJARL_RL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/rl/*.cpp)
add_library(hjarl_rl ${HJARL_RL_SOURCES})
target_include_directories(hjarl_rl PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(hjarl_rl PUBLIC hjarl_nn Threads::Threads PRIVATE nlohmann_json::nlohmann_json)

# `hjarl train`: the learner and W rollout workers in one process over the in-process channels; `hjarl eval`
# (hjarl_eval's command line); `hjarl experiment` (train, evaluate, report).
if(TARGET hjarl_worker)
  file(GLOB HJARL_APP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/app/*.cpp)
  add_executable(hjarl ${HJARL_APP_SOURCES})
  target_link_libraries(hjarl PRIVATE hjarl_worker hjarl_eval hjarl_rl hjarl_hj CLI11::CLI11 spdlog::spdlog)
endif()

# The same channels over DDS (hjarl-learner, hjarl-worker, hjarl-monitor).
add_subdirectory(dds)
add_subdirectory(logging)  # CSV and TensorBoard logs of a run
