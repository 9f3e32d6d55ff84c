# The ROS bag reader, on Debian 12's ROS 1 libraries (scripts/setup.sh installs
# them). Found by hand: `pkg-config rosbag` fails on Debian 12 because rosbag's
# headers include pluginlib, which Debian ships as ROS 2's, with its ROS 2
# utility headers one folder down (/usr/include/pluginlib/pluginlib/...).
# Without them the bag importer is left out (roctomap import bag says so).
option(ROCTOMAP_ROSBAG "Build the ROS bag importer when the ROS 1 libraries are found" ON)
if(NOT ROCTOMAP_ROSBAG)
  message(STATUS "roctomap: ROS bag import OFF (ROCTOMAP_ROSBAG=OFF)")
  return()
endif()
set(_hdrs rosbag/bag.h sensor_msgs/PointCloud2.h nav_msgs/Odometry.h tf2_msgs/TFMessage.h tf2/buffer_core.h
    console_bridge/console.h)
set(_nested pluginlib/class_loader.hpp class_loader/class_loader.hpp rcpputils/filesystem_helper.hpp
    rcutils/types.h ament_index_cpp/get_package_prefix.hpp)
set(_libs rosbag rosbag_storage roscpp_serialization rostime cpp_common console_bridge boost_filesystem
    class_loader ament_index_cpp rcutils tinyxml2 tf2)
set(_missing "")
set(_dirs "")
foreach(h ${_hdrs})
  string(MAKE_C_IDENTIFIER "${h}" id)
  find_path(ROCTOMAP_ROS_INC_${id} ${h})
  if(ROCTOMAP_ROS_INC_${id})
    list(APPEND _dirs ${ROCTOMAP_ROS_INC_${id}})
  else()
    list(APPEND _missing ${h})
  endif()
endforeach()
foreach(h ${_nested})
  string(MAKE_C_IDENTIFIER "${h}" id)
  get_filename_component(top ${h} DIRECTORY)
  find_path(ROCTOMAP_ROS_INC_${id} ${h} PATH_SUFFIXES ${top})
  if(ROCTOMAP_ROS_INC_${id})
    list(APPEND _dirs ${ROCTOMAP_ROS_INC_${id}})
  else()
    list(APPEND _missing ${h})
  endif()
endforeach()
set(_lib_paths "")
foreach(l ${_libs})
  find_library(ROCTOMAP_ROS_LIB_${l} ${l})
  if(ROCTOMAP_ROS_LIB_${l})
    list(APPEND _lib_paths ${ROCTOMAP_ROS_LIB_${l}})
  else()
    list(APPEND _missing lib${l})
  endif()
endforeach()

if(_missing)
  message(STATUS "roctomap: ROS bag import OFF (not found: ${_missing}); scripts/setup.sh installs the ROS 1 packages")
  return()
endif()
message(STATUS "roctomap: ROS bag import ON")
list(REMOVE_DUPLICATES _dirs)
add_library(roctomap_rosbag bag_reader.cpp)
# ROS 1's generated message headers use std::allocator<void>::rebind, which
# C++20 removed: this library (and only it) is C++17, so the headers it shares
# with the rest (bag_reader.hpp and what it includes) stay C++17 too.
set_target_properties(roctomap_rosbag PROPERTIES CXX_STANDARD 17)
target_link_libraries(roctomap_rosbag PUBLIC roctomap_data PRIVATE ${_lib_paths})
# SYSTEM: ROS's headers are not held to our warning flags.
target_include_directories(roctomap_rosbag SYSTEM PRIVATE ${_dirs})
# What a test needs to write bags with the same libraries.
set(ROCTOMAP_ROS_INCLUDE_DIRS ${_dirs} CACHE INTERNAL "")
set(ROCTOMAP_ROS_LIBRARIES ${_lib_paths} CACHE INTERNAL "")
