# hjarl_common: configuration reading, hashing, logging setup, shared by every component.
file(GLOB HJARL_COMMON_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(hjarl_common ${HJARL_COMMON_SOURCES})
target_include_directories(hjarl_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(hjarl_common PUBLIC hjarl_options yaml-cpp nlohmann_json::nlohmann_json spdlog::spdlog
  PRIVATE OpenSSL::Crypto)
