# hjarl_hj: grids, schemes, HJI solver, systems, interpolation, value-function files. No DDS, no OpenCV.
file(GLOB HJARL_HJ_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/src/systems/*.cpp)
add_library(hjarl_hj ${HJARL_HJ_SOURCES})
target_include_directories(hjarl_hj PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(hjarl_hj PUBLIC hjarl_common OpenMP::OpenMP_CXX Threads::Threads nlohmann_json::nlohmann_json)

# hjarl_hj_plot: figures of value functions (OpenCV), kept apart so the numerics link no imaging library.
file(GLOB HJARL_HJ_PLOT_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/plot/*.cpp)
add_library(hjarl_hj_plot ${HJARL_HJ_PLOT_SOURCES})
target_include_directories(hjarl_hj_plot PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(hjarl_hj_plot PUBLIC hjarl_hj PRIVATE ${OpenCV_LIBS})
target_include_directories(hjarl_hj_plot SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})

file(GLOB HJARL_SOLVER_APP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/app/*.cpp)
add_executable(hjarl-solver ${HJARL_SOLVER_APP_SOURCES})
target_link_libraries(hjarl-solver PRIVATE hjarl_hj hjarl_hj_plot hjarl_value_service CLI11::CLI11 spdlog::spdlog)

# hjarl_value_service: the DDS side of value functions (service and client); hjarl_hj stays DDS-free.
file(GLOB HJARL_VALUE_SERVICE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/service/src/*.cpp)
add_library(hjarl_value_service ${HJARL_VALUE_SERVICE_SOURCES})
target_include_directories(hjarl_value_service PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/service/include)
target_link_libraries(hjarl_value_service PUBLIC hjarl_hj hjarl_dds PRIVATE hjarl_options)
