include(GoogleTest)
# One test executable per library; every *.cpp in the folder is part of it.
function(hjarl_test_suite name folder)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${folder}/*.cpp)
  add_executable(${name} ${sources})
  target_link_libraries(${name} PRIVATE ${ARGN} GTest::gtest GTest::gtest_main GTest::gmock)
  target_compile_definitions(${name} PRIVATE HJARL_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    HJARL_BINARY_DIR="${PROJECT_BINARY_DIR}")
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
endfunction()

hjarl_test_suite(test_common common hjarl_common)
hjarl_test_suite(test_hj hj hjarl_hj hjarl_hj_plot)
