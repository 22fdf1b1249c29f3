# The ROS 2 package floorplan_localizer (package.xml): ament_cmake, because rosidl generates
# the interface types only from an ament_cmake package, and the node and its message type
# share the package name. This file
# - generates msg/*.msg for C, C++ and Python (rosidl_default_generators),
# - builds the node, the Rust crate of this repository, with cargo, and installs it as
#   lib/floorplan_localizer/floorplan_localizer (`ros2 run floorplan_localizer floorplan_localizer`),
# - installs launch files to share/floorplan_localizer/launch and params files to
#   share/floorplan_localizer/config.
# `cargo build` in the repository keeps working on its own; both use the same cargo target
# directory (FPL_CARGO_TARGET_DIR, default: $CARGO_TARGET_DIR, else the repository's target/),
# so neither rebuilds what the other built with the same profile (FPL_CARGO_PROFILE).
#   colcon build --cmake-args -DFPL_CARGO_PROFILE=release
cmake_minimum_required(VERSION 3.8)
project(floorplan_localizer C CXX)

find_package(ament_cmake REQUIRED)
find_package(rosidl_default_generators REQUIRED)
find_package(std_msgs REQUIRED)
find_package(geometry_msgs REQUIRED)

rosidl_generate_interfaces(${PROJECT_NAME}
  "msg/ChunkAlignment.msg"
  DEPENDENCIES std_msgs geometry_msgs
)

# The Python types of the dependencies, as the PyPI wheels of ROS 2 ship them, name the
# include folders of the Python and NumPy they were built with (/opt/python/cp3XX-cp3XX/...),
# which do not exist here; CMake refuses targets with missing include folders. Such a folder
# is replaced by this Python's or NumPy's own (found by rosidl_generator_py above). Targets of a regular
# ROS 2 installation name folders that exist and are left as they are.
get_property(fpl_imported DIRECTORY PROPERTY IMPORTED_TARGETS)
foreach(fpl_target IN LISTS fpl_imported)
  get_target_property(fpl_dirs ${fpl_target} INTERFACE_INCLUDE_DIRECTORIES)
  if(NOT fpl_dirs)
    continue()
  endif()
  set(fpl_fixed "")
  set(fpl_changed FALSE)
  foreach(fpl_dir IN LISTS fpl_dirs)
    if(EXISTS "${fpl_dir}")
      list(APPEND fpl_fixed "${fpl_dir}")
    elseif(fpl_dir MATCHES "/numpy/(_core|core)/include$" AND Python3_NumPy_INCLUDE_DIRS)
      list(APPEND fpl_fixed ${Python3_NumPy_INCLUDE_DIRS})
      set(fpl_changed TRUE)
    elseif(fpl_dir MATCHES "/include/python3\\.[0-9]+$" AND Python3_INCLUDE_DIRS)
      list(APPEND fpl_fixed ${Python3_INCLUDE_DIRS})
      set(fpl_changed TRUE)
    else()
      list(APPEND fpl_fixed "${fpl_dir}")
    endif()
  endforeach()
  if(fpl_changed)
    set_target_properties(${fpl_target} PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${fpl_fixed}")
  endif()
endforeach()

# --- The node: cargo builds the crate's binary ---
# The real path: cargo identifies a package by its manifest's path, so a workspace that holds
# this repository through a symbolic link must name the same path as `cargo build` run in the
# repository, or cargo would build the crate a second time.
get_filename_component(fpl_source_dir "${CMAKE_CURRENT_SOURCE_DIR}" REALPATH)
find_program(FPL_CARGO cargo HINTS "$ENV{CARGO_HOME}/bin" "$ENV{HOME}/.cargo/bin" REQUIRED)
set(FPL_CARGO_PROFILE "release" CACHE STRING
  "cargo profile of the node binary (release, dev, test, bench or one of Cargo.toml)")
if(DEFINED ENV{CARGO_TARGET_DIR} AND NOT "$ENV{CARGO_TARGET_DIR}" STREQUAL "")
  set(fpl_default_target_dir "$ENV{CARGO_TARGET_DIR}")
else()
  set(fpl_default_target_dir "${fpl_source_dir}/target")
endif()
set(FPL_CARGO_TARGET_DIR "${fpl_default_target_dir}" CACHE PATH
  "cargo target directory (shared with `cargo build` in the repository)")
# cargo writes the dev and test profiles to debug/, release and bench to release/, any
# other profile to a folder of its name.
if(FPL_CARGO_PROFILE STREQUAL "dev" OR FPL_CARGO_PROFILE STREQUAL "test")
  set(fpl_profile_dir "debug")
elseif(FPL_CARGO_PROFILE STREQUAL "bench")
  set(fpl_profile_dir "release")
else()
  set(fpl_profile_dir "${FPL_CARGO_PROFILE}")
endif()
set(fpl_node_binary "${FPL_CARGO_TARGET_DIR}/${fpl_profile_dir}/floorplan_localizer")

# Always run: cargo itself knows what is up to date (a no-op when nothing changed).
add_custom_target(floorplan_localizer_node ALL
  COMMAND ${CMAKE_COMMAND} -E env "CARGO_TARGET_DIR=${FPL_CARGO_TARGET_DIR}"
    ${FPL_CARGO} build
      --manifest-path "${fpl_source_dir}/Cargo.toml"
      --profile ${FPL_CARGO_PROFILE}
      --bin floorplan_localizer
  WORKING_DIRECTORY "${fpl_source_dir}"
  BYPRODUCTS "${fpl_node_binary}"
  COMMENT "cargo build --profile ${FPL_CARGO_PROFILE} --bin floorplan_localizer"
  USES_TERMINAL
  VERBATIM
)

install(PROGRAMS "${fpl_node_binary}" DESTINATION lib/${PROJECT_NAME})
# The launch files that start the installed node (`*_path.launch.*` start a binary by its
# path, for users without colcon, and are not installed).
install(DIRECTORY launch_examples/
  DESTINATION share/${PROJECT_NAME}/launch
  FILES_MATCHING PATTERN "*.launch.py" PATTERN "*.launch.xml" PATTERN "*.rviz"
  PATTERN "*_path.launch.*" EXCLUDE
)
install(DIRECTORY config/ DESTINATION share/${PROJECT_NAME}/config FILES_MATCHING PATTERN "*.yaml")
install(DIRECTORY launch_examples/
  DESTINATION share/${PROJECT_NAME}/config
  FILES_MATCHING PATTERN "*.yaml"
)

ament_export_dependencies(rosidl_default_runtime)
ament_package()
