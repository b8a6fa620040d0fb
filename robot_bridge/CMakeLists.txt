# hjarl_bridge: the robot bridge. The logic (game frame, safety supervisor, command clamping, unicycle model,
# controllers, the game runner) uses no DDS; ros2_wire.cpp, bridge_app.cpp and tb3_sim.cpp are the thin DDS
# wiring the two executables run.
add_library(hjarl_bridge
  src/commands.cpp src/safety.cpp src/controllers.cpp src/game.cpp src/cli_parsing.cpp
  src/ros2_wire.cpp src/bridge_app.cpp src/tb3_sim.cpp)
target_include_directories(hjarl_bridge PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(hjarl_bridge PUBLIC hjarl_options hjarl_dds hjarl_sim hjarl_nn hjarl_rl nlohmann_json::nlohmann_json
  spdlog::spdlog)

add_executable(hjarl-bridge app/hjarl_bridge.cpp)
target_link_libraries(hjarl-bridge PRIVATE hjarl_bridge CLI11::CLI11)
add_executable(hjarl-tb3-sim app/hjarl_tb3_sim.cpp)
target_link_libraries(hjarl-tb3-sim PRIVATE hjarl_bridge CLI11::CLI11)

# test_bridge (tests/CMakeLists.txt) runs both executables, and test_eval too (`hjarl experiment reach-avoid-dubins
# --robots sim`): build them with those suites. The suites are defined after this folder, so the dependency is
# added once the whole project has been read.
function(hjarl_bridge_test_dependencies)
  foreach(suite test_bridge test_eval)
    if(TARGET ${suite})
      add_dependencies(${suite} hjarl-bridge hjarl-tb3-sim)
    endif()
  endforeach()
endfunction()
cmake_language(DEFER DIRECTORY ${PROJECT_SOURCE_DIR} CALL hjarl_bridge_test_dependencies)
