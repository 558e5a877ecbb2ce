# FindOpenCV: find_package(OpenCV COMPONENTS core imgproc imgcodecs) on Debian 12 with only the
# per-module packages (libopencv-core-dev, libopencv-imgproc-dev, libopencv-imgcodecs-dev).
# Those install headers and libraries but not OpenCVConfig.cmake, which only comes with the
# libopencv-dev meta package (~800 MB more, VTK and MPI included).
#
# Uses OpenCV's own package configuration when it is installed; otherwise finds the requested
# components and defines what OpenCVConfig.cmake defines for them: the imported targets
# opencv_<component>, OpenCV_LIBS, OpenCV_INCLUDE_DIRS, OpenCV_VERSION and OpenCV_FOUND.

find_package(OpenCV CONFIG QUIET COMPONENTS ${OpenCV_FIND_COMPONENTS})
if(OpenCV_FOUND)
  return()
endif()

if(NOT OpenCV_FIND_COMPONENTS)
  set(OpenCV_FIND_COMPONENTS core)
endif()

find_path(OpenCV_INCLUDE_DIR opencv2/core.hpp PATH_SUFFIXES opencv4)
mark_as_advanced(OpenCV_INCLUDE_DIR)

if(OpenCV_INCLUDE_DIR AND EXISTS "${OpenCV_INCLUDE_DIR}/opencv2/core/version.hpp")
  file(STRINGS "${OpenCV_INCLUDE_DIR}/opencv2/core/version.hpp" _opencv_version_lines
       REGEX "^#define CV_VERSION_(MAJOR|MINOR|REVISION)[ \t]+[0-9]+")
  foreach(_part MAJOR MINOR REVISION)
    string(REGEX REPLACE ".*#define CV_VERSION_${_part}[ \t]+([0-9]+).*" "\\1" _opencv_${_part}
           "${_opencv_version_lines}")
  endforeach()
  set(OpenCV_VERSION "${_opencv_MAJOR}.${_opencv_MINOR}.${_opencv_REVISION}")
  unset(_opencv_version_lines)
endif()

set(OpenCV_LIBS "")
set(OpenCV_INCLUDE_DIRS "${OpenCV_INCLUDE_DIR}")
foreach(_component IN LISTS OpenCV_FIND_COMPONENTS)
  find_library(OpenCV_${_component}_LIBRARY NAMES opencv_${_component})
  mark_as_advanced(OpenCV_${_component}_LIBRARY)
  if(OpenCV_${_component}_LIBRARY AND OpenCV_INCLUDE_DIR)
    set(OpenCV_${_component}_FOUND TRUE)
    if(NOT TARGET opencv_${_component})
      add_library(opencv_${_component} UNKNOWN IMPORTED)
      set_target_properties(opencv_${_component} PROPERTIES
        IMPORTED_LOCATION "${OpenCV_${_component}_LIBRARY}"
        INTERFACE_INCLUDE_DIRECTORIES "${OpenCV_INCLUDE_DIR}")
    endif()
    list(APPEND OpenCV_LIBS opencv_${_component})
  else()
    set(OpenCV_${_component}_FOUND FALSE)
  endif()
endforeach()

include(FindPackageHandleStandardArgs)
find_package_handle_standard_args(OpenCV
  REQUIRED_VARS OpenCV_INCLUDE_DIR
  VERSION_VAR OpenCV_VERSION
  HANDLE_COMPONENTS)
