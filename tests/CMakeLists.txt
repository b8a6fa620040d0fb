include(GoogleTest)
# One test executable per library; every *.cpp in the folder is part of it.
function(hjarl_test_suite name folder)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${folder}/*.cpp)
  add_executable(${name} ${sources})
  target_link_libraries(${name} PRIVATE ${ARGN} GTest::gtest GTest::gtest_main GTest::gmock)
  target_compile_definitions(${name} PRIVATE HJARL_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    HJARL_BINARY_DIR="${PROJECT_BINARY_DIR}")
  # ctest runs suites side by side (-j): one OpenMP thread per test process keeps the cores from being
  # oversubscribed, where spinning OpenMP barriers make a solve many times slower. Thread-count
  # independence has its own test (test_solver_kernels.cpp sets the threads it needs).
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60
    PROPERTIES TIMEOUT 600 ENVIRONMENT "OMP_NUM_THREADS=1;OMP_WAIT_POLICY=passive")
endfunction()

hjarl_test_suite(test_common common hjarl_common)
hjarl_test_suite(test_idl idl hjarl_msgs hjarl_dds)
hjarl_test_suite(test_hj hj hjarl_hj hjarl_hj_plot)
add_dependencies(test_hj hjarl-solver)  # the CLI tests run the binary
# Suites of the libraries that are still being built join as their targets appear.
foreach(suite sim:hjarl_sim nn:hjarl_nn rl:hjarl_rl worker:hjarl_worker eval:hjarl_eval bridge:hjarl_bridge logs:hjarl_run_logs)
  string(REPLACE ":" ";" parts ${suite})
  list(GET parts 0 folder)
  list(GET parts 1 library)
  file(GLOB suite_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${folder}/*.cpp)
  if(TARGET ${library} AND suite_sources)
    hjarl_test_suite(test_${folder} ${folder} ${library})
  endif()
endforeach()
# Multi-process: the tests start `hjarl-solver serve` as a separate process.
hjarl_test_suite(test_service service hjarl_value_service)
add_dependencies(test_service hjarl-solver)
hjarl_test_suite(test_channels channels hjarl_channels_dds)
add_dependencies(test_channels hjarl-monitor hjarl-learner hjarl-worker)
if(TARGET test_eval)
  add_dependencies(test_eval hjarl hjarl-eval)  # the CLI tests run both
endif()
