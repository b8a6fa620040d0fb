# hjarl_sim: dynamics, integrators (SUNDIALS ARKODE and a plain RK4), environments, disturbance sources.
# No DDS: the hjarl-worker executable (a later stage) wires this library to the network.
#
# Debian's libsundials-dev ships no usable CMake package config, so the pieces are found directly.
find_path(SUNDIALS_INCLUDE_DIR arkode/arkode_erkstep.h REQUIRED)
find_library(SUNDIALS_ARKODE_LIBRARY sundials_arkode REQUIRED)
find_library(SUNDIALS_NVECSERIAL_LIBRARY sundials_nvecserial REQUIRED)

file(GLOB HJARL_SIM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(hjarl_sim ${HJARL_SIM_SOURCES})
target_include_directories(hjarl_sim PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_include_directories(hjarl_sim SYSTEM PRIVATE ${SUNDIALS_INCLUDE_DIR})
target_link_libraries(hjarl_sim PUBLIC hjarl_options hjarl_hj hjarl_common
  PRIVATE ${SUNDIALS_ARKODE_LIBRARY} ${SUNDIALS_NVECSERIAL_LIBRARY})

# hjarl_worker: the rollout worker's loop (weights in, experience out) over the training channels.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/worker/CMakeLists.txt)
  add_subdirectory(worker)
endif()

# hjarl_eval: capture maps, critic maps and episode statistics of trained policies (OpenCV figures).
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/evaluation/CMakeLists.txt)
  add_subdirectory(evaluation)
endif()

# hjarl-worker: the rollout workers of a multi-process run, over DDS.
if(TARGET hjarl_worker)
  add_executable(hjarl-worker app/worker_main.cpp)
  target_link_libraries(hjarl-worker PRIVATE hjarl_worker hjarl_channels_dds hjarl_value_service CLI11::CLI11
    spdlog::spdlog nlohmann_json::nlohmann_json hjarl_options)
endif()
