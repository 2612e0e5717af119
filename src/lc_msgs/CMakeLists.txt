cmake_minimum_required(VERSION 3.8)
project(lc_msgs)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(std_msgs REQUIRED)
find_package(builtin_interfaces REQUIRED)

# The PyPI ROS 2 wheels export <pkg>::<pkg>__rosidl_generator_py targets whose
# INTERFACE_INCLUDE_DIRECTORIES name the Python include directory of the image they
# were built in (/opt/python/...). Point them at this interpreter's real include
# directory; on a regular ROS install the path already exists and nothing changes.
find_package(Python3 REQUIRED COMPONENTS Interpreter Development)
foreach(dep std_msgs builtin_interfaces)
  set(target "${dep}::${dep}__rosidl_generator_py")
  if(TARGET ${target})
    get_target_property(dirs ${target} INTERFACE_INCLUDE_DIRECTORIES)
    set(fixed "")
    foreach(dir IN LISTS dirs)
      if(NOT EXISTS "${dir}")
        set(dir "${Python3_INCLUDE_DIRS}")
      endif()
      list(APPEND fixed "${dir}")
    endforeach()
    set_target_properties(${target} PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${fixed}")
  endif()
endforeach()

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/VehicleState.msg"
  "msg/TrafficState.msg"
  "msg/LaneChangeRequest.msg"
  "msg/LaneChangePlan.msg"
  "msg/ParetoFront.msg"
  "msg/ControlCommand.msg"
  "msg/DriverTable.msg"
  "msg/Signature.msg"
  "msg/VehicleEvent.msg"
  "msg/MergeAdvice.msg"
  DEPENDENCIES std_msgs builtin_interfaces
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
