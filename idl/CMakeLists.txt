# hjarl_msgs: every wire type, generated at build time by fastddsgen (no generated code is committed).
# -typeros2 gives ROS 2's type names (geometry_msgs::msg::dds_::Twist_), so plain DDS peers and ROS 2 robots
# match; -cs keeps the IDL's case. Type names must be
# unique across packages (the included types are regenerated beside each file; only each file's own are compiled).
find_package(fastcdr REQUIRED)
find_package(fastrtps REQUIRED)
find_program(FASTDDSGEN fastddsgen REQUIRED)

# ros2/: ROS 2's own types with their real layouts; hjarl/: the project's types (module hjarl::msg).
file(GLOB_RECURSE HJARL_IDL_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/ros2/*.idl
  ${CMAKE_CURRENT_SOURCE_DIR}/hjarl/*.idl)
set(generated_dir ${CMAKE_CURRENT_BINARY_DIR}/generated)
set(generated_sources)
set(generated_outputs)
set(generate_commands)
# One fastddsgen run per file, into generated/<package>/msg/: its headers include their dependencies either
# by bare name (same folder) or by package path (from generated/), and both resolve. The runs go one after
# another in a single build step: fastddsgen rewrites the included types beside each file and preprocesses
# through temporary files, so two runs at once corrupt each other's output.
foreach(idl ${HJARL_IDL_FILES})
  get_filename_component(type ${idl} NAME_WE)
  file(RELATIVE_PATH rel ${CMAKE_CURRENT_SOURCE_DIR} ${idl})   # ros2/geometry_msgs/msg/Twist.idl
  string(FIND ${rel} "/" slash)                                # drop the root folder:
  math(EXPR after "${slash} + 1")
  string(SUBSTRING ${rel} ${after} -1 rel)                     # geometry_msgs/msg/Twist.idl
  get_filename_component(rel_dir ${rel} DIRECTORY)
  set(out ${generated_dir}/${rel_dir})
  list(APPEND generated_outputs ${out}/${type}.cxx ${out}/${type}PubSubTypes.cxx ${out}/${type}.h
       ${out}/${type}PubSubTypes.h)
  list(APPEND generated_sources ${out}/${type}.cxx ${out}/${type}PubSubTypes.cxx)
  list(APPEND generate_commands
       COMMAND ${CMAKE_COMMAND} -E make_directory ${out}
       COMMAND ${FASTDDSGEN} -typeros2 -cs -replace -d ${out} -I ${CMAKE_CURRENT_SOURCE_DIR}/ros2
               -I ${CMAKE_CURRENT_SOURCE_DIR}/hjarl ${idl})
endforeach()
add_custom_command(
  OUTPUT ${generated_outputs}
  ${generate_commands}
  DEPENDS ${HJARL_IDL_FILES}
  COMMENT "fastddsgen: generating the wire types"
  VERBATIM)

add_library(hjarl_msgs STATIC ${generated_sources})
target_include_directories(hjarl_msgs SYSTEM PUBLIC ${generated_dir})
target_link_libraries(hjarl_msgs PUBLIC fastcdr fastrtps)
# Generated code: not ours to warn about.
target_compile_options(hjarl_msgs PRIVATE -w)
set_target_properties(hjarl_msgs PROPERTIES POSITION_INDEPENDENT_CODE ON)

# hjarl_dds: the typed pub/sub and request/reply layer over Fast DDS (QoS per topic kind, loud events).
add_library(hjarl_dds src/qos.cpp src/participant.cpp src/endpoint_events.cpp)
target_include_directories(hjarl_dds PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(hjarl_dds PUBLIC hjarl_msgs spdlog::spdlog PRIVATE hjarl_options)
