# Finds the few PCL 1.13 libraries percas links, without PCL's own CMake
# config (see CMakeLists.txt for why). Defines the imported target percas_pcl.
find_path(PCL_INCLUDE_DIR pcl/point_types.h PATH_SUFFIXES pcl-1.13 pcl-1.12 REQUIRED)
set(_percas_pcl_targets)
foreach(component common io io_ply features search kdtree octree segmentation sample_consensus filters)
  find_library(PCL_${component}_LIBRARY NAMES pcl_${component} REQUIRED)
  list(APPEND _percas_pcl_targets ${PCL_${component}_LIBRARY})
endforeach()
find_package(Boost 1.65 REQUIRED)
add_library(percas_pcl INTERFACE IMPORTED)
# SYSTEM: PCL's headers do not build warning-free under -Wextra -Wpedantic.
target_include_directories(percas_pcl SYSTEM INTERFACE ${PCL_INCLUDE_DIR} ${Boost_INCLUDE_DIRS})
target_link_libraries(percas_pcl INTERFACE ${_percas_pcl_targets} Eigen3::Eigen)
