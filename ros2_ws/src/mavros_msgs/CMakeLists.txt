cmake_minimum_required(VERSION 3.16)
project(mavros_msgs)

# The suite's copy of MAVROS's mavros_msgs/PositionTarget, for machines without MAVROS.
# Where MAVROS is installed its own mavros_msgs must win: when another prefix of the ament
# index (AMENT_PREFIX_PATH, other than this package's install prefix) has a mavros_msgs,
# this package builds and installs nothing, not even its ament index entry.
set(_mavros_msgs_own_prefix "${CMAKE_INSTALL_PREFIX}")
get_filename_component(_mavros_msgs_own_prefix "${_mavros_msgs_own_prefix}" ABSOLUTE)
string(REPLACE ":" ";" _mavros_msgs_prefixes "$ENV{AMENT_PREFIX_PATH}")
foreach(_prefix IN LISTS _mavros_msgs_prefixes)
  if(_prefix STREQUAL "")
    continue()
  endif()
  get_filename_component(_prefix_absolute "${_prefix}" ABSOLUTE)
  if(NOT _prefix_absolute STREQUAL _mavros_msgs_own_prefix AND
     EXISTS "${_prefix_absolute}/share/ament_index/resource_index/packages/mavros_msgs")
    message(STATUS "mavros_msgs: using the installed mavros_msgs of ${_prefix_absolute}; "
                   "the suite's copy is not built")
    return()
  endif()
endforeach()

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(geometry_msgs REQUIRED)
find_package(std_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/PositionTarget.msg"
  DEPENDENCIES geometry_msgs std_msgs
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
