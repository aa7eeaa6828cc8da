# Finds Debian 12's ROS 1 libraries (docs/ros.md, docs/dependencies.md) and makes the interface
# target stereomap_ros_deps: rosbag_storage and the messages for bags, roscpp and
# message_filters for the live node (`stereomap ros`). Debian's CMake configs cannot be used: rosbag_storage's pulls in
# ROS 2's ament through pluginlib and runs its Python at configure time, and its pkg-config file
# requires a pluginlib.pc that Debian does not ship. So headers and libraries are found one by
# one; ROS 2's packages keep their headers one folder deeper (/usr/include/NAME/NAME), hence
# the include folders for pluginlib and what it includes.
#
# Sets STEREOMAP_HAVE_ROS (ON when everything was found) and STEREOMAP_ROS_MISSING (what was not).

set(STEREOMAP_ROS_MISSING "")
set(stereomap_ros_includes "")
# HEADER or HEADER:FOLDER, FOLDER being where below /usr/include a ROS 2 package keeps it.
foreach(entry rosbag/bag.h sensor_msgs/Image.h sensor_msgs/CompressedImage.h
        sensor_msgs/CameraInfo.h nav_msgs/Odometry.h nav_msgs/OccupancyGrid.h nav_msgs/Path.h
        tf2_msgs/TFMessage.h visualization_msgs/Marker.h map_msgs/OccupancyGridUpdate.h
        ros/ros.h message_filters/sync_policies/approximate_time.h xmlrpcpp/XmlRpcValue.h
        pluginlib/class_loader.hpp:pluginlib
        class_loader/multi_library_class_loader.hpp:class_loader
        rcpputils/shared_library.hpp:rcpputils rcutils/types.h:rcutils
        ament_index_cpp/get_package_prefix.hpp:ament_index_cpp)
  string(REPLACE ":" ";" parts "${entry}")
  list(GET parts 0 header)
  list(LENGTH parts n)
  set(suffix "")
  if(n GREATER 1)
    list(GET parts 1 suffix)
  endif()
  string(MAKE_C_IDENTIFIER "${header}" var)
  find_path(STEREOMAP_ROS_INC_${var} ${header} PATH_SUFFIXES ${suffix})
  if(NOT STEREOMAP_ROS_INC_${var})
    list(APPEND STEREOMAP_ROS_MISSING ${header})
  else()
    list(APPEND stereomap_ros_includes ${STEREOMAP_ROS_INC_${var}})
  endif()
endforeach()
set(stereomap_ros_libraries "")
foreach(lib rosbag_storage roscpp_serialization rostime cpp_common console_bridge boost_filesystem
        roscpp rosconsole xmlrpcpp message_filters)
  find_library(STEREOMAP_ROS_LIB_${lib} ${lib})
  if(NOT STEREOMAP_ROS_LIB_${lib})
    list(APPEND STEREOMAP_ROS_MISSING lib${lib})
  else()
    list(APPEND stereomap_ros_libraries ${STEREOMAP_ROS_LIB_${lib}})
  endif()
endforeach()

if(STEREOMAP_ROS_MISSING)
  set(STEREOMAP_HAVE_ROS OFF)
else()
  set(STEREOMAP_HAVE_ROS ON)
  list(REMOVE_DUPLICATES stereomap_ros_includes)
  list(REMOVE_ITEM stereomap_ros_includes /usr/include)
  add_library(stereomap_ros_deps INTERFACE)
  # SYSTEM: ROS's headers are not ours to keep warning-free.
  target_include_directories(stereomap_ros_deps SYSTEM INTERFACE ${stereomap_ros_includes})
  target_link_libraries(stereomap_ros_deps INTERFACE ${stereomap_ros_libraries} Threads::Threads)
endif()
