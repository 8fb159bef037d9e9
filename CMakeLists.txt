# Two builds from this one file:
#  - scikit-build-core (`pip install .`, scripts/setup.sh): the extension goes into the wheel/venv;
#  - catkin (`catkin_make` / `catkin build` in a workspace, as on a ROS Noetic robot PC): the extension
#    goes into the devel/install space next to a relay of python/telemoma (setup.py, catkin_python_setup).
# 3.16: Ubuntu 20.04's CMake (Noetic); the scikit-build-core path asks pip for a newer one.
cmake_minimum_required(VERSION 3.16)
project(telemoma LANGUAGES CXX)
if(CATKIN_DEVEL_PREFIX OR CATKIN_TOPLEVEL OR catkin_FOUND)
  set(TELEMOMA_CATKIN ON)
else()
  set(TELEMOMA_CATKIN OFF)
endif()

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

if(TELEMOMA_CATKIN)
  # Executables in the checkout that are developer tools (scripts/, bench/), not part of the package.
  #catkin_lint: ignore uninstalled_script
  find_package(catkin REQUIRED)
  catkin_python_setup()
  catkin_package()
  if(Python_FOUND AND NOT Python_INCLUDE_DIRS)
    # Debian 13's catkin finds its Python with FindPython, the interpreter only; pybind11 then takes that
    # Python as found and compiles without Python.h. Give it that Python's header directory (a second
    # find_package(Python) is what catkin_lint calls a duplicate). Noetic's and Debian 12's catkin use
    # FindPythonInterp: pybind11 finds the headers itself there.
    execute_process(COMMAND ${Python_EXECUTABLE} -c "import sysconfig; print(sysconfig.get_paths()['include'])"
      OUTPUT_VARIABLE Python_INCLUDE_DIRS OUTPUT_STRIP_TRAILING_WHITESPACE RESULT_VARIABLE _telemoma_py_rc)
    if(NOT _telemoma_py_rc EQUAL 0 OR NOT EXISTS "${Python_INCLUDE_DIRS}/Python.h")
      message(FATAL_ERROR "no Python.h for ${Python_EXECUTABLE} (${Python_INCLUDE_DIRS}): install python3-dev")
    endif()
  endif()
else()
  find_package(Python 3.8 REQUIRED COMPONENTS Interpreter Development.Module)
endif()
# catkin: pybind11 (Ubuntu/Debian pybind11-dev) uses the Python catkin configured (PYTHON_EXECUTABLE).
find_package(pybind11 CONFIG REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(orocos_kdl REQUIRED)
# urdfdom's CMake config is fine on Debian; kdl_parser's is not (it drags in ament), so the
# URDF -> chain conversion lives in this project (src/telemoma_cpp/urdf_reader.cpp).
find_package(urdfdom REQUIRED)
find_package(urdfdom_headers REQUIRED)
find_package(console_bridge REQUIRED)  # urdfdom's error messages are collected into the exceptions

set(TELEMOMA_CPP_SOURCES
  src/telemoma_cpp/model.cpp
  src/telemoma_cpp/urdf_reader.cpp
  src/telemoma_cpp/urdf_tree.cpp
  src/telemoma_cpp/collision.cpp
  src/telemoma_cpp/kinematics.cpp
  src/telemoma_cpp/global_ik.cpp
  src/telemoma_cpp/tracking_ik.cpp
  src/telemoma_cpp/base_mapping.cpp
  src/telemoma_cpp/kdl_solvers.cpp
  src/telemoma_cpp/benchmark.cpp
  src/telemoma_cpp/module.cpp)
if(TELEMOMA_CATKIN)
  # pybind11_add_module by hand: Noetic's pybind11 (2.4) has no pybind11_extension(), and catkin_lint
  # follows targets made by add_library.
  add_library(_kinematics MODULE ${TELEMOMA_CPP_SOURCES})
  target_link_libraries(_kinematics PRIVATE pybind11::module)
  set_target_properties(_kinematics PROPERTIES PREFIX "" SUFFIX "${PYTHON_MODULE_EXTENSION}"
    CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
else()
  pybind11_add_module(_kinematics MODULE ${TELEMOMA_CPP_SOURCES})
endif()
target_include_directories(_kinematics PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src/telemoma_cpp
  ${orocos_kdl_INCLUDE_DIRS} ${urdfdom_INCLUDE_DIRS} ${urdfdom_headers_INCLUDE_DIRS} ${console_bridge_INCLUDE_DIRS})
target_link_libraries(_kinematics PRIVATE Eigen3::Eigen ${orocos_kdl_LIBRARIES} ${urdfdom_LIBRARIES}
  ${console_bridge_LIBRARIES})
target_compile_options(_kinematics PRIVATE -O3 -Wall -Wextra)
# Eigen vectorisation without tying the binary to the build machine's CPU.
target_compile_definitions(_kinematics PRIVATE EIGEN_NO_DEBUG)
if(TELEMOMA_CATKIN)
  # Next to catkin's relay of python/telemoma in the devel space, so `import telemoma._kinematics` works
  # after `source devel/setup.bash`; installed beside the Python package by `catkin_make install`.
  set_target_properties(_kinematics PROPERTIES
    LIBRARY_OUTPUT_DIRECTORY ${CATKIN_DEVEL_PREFIX}/${CATKIN_PACKAGE_PYTHON_DESTINATION})
  # control_msgs and topic_tools' MuxSelect for a ROS without them (Debian): generated into the source
  # package as scripts/setup.sh does; a robot PC's installed packages still win at import time. No .pth
  # into the system Python: importing telemoma.msgs puts the generated roots on sys.path itself.
  add_custom_target(${PROJECT_NAME}_msgs ALL
    COMMAND ${CMAKE_COMMAND} -E env PYTHONPATH=${CMAKE_CURRENT_SOURCE_DIR}/python
            ${PYTHON_EXECUTABLE} -m telemoma.msgs.generate --quiet --no-pth
    WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}
    COMMENT "telemoma: generating control_msgs/topic_tools Python classes")
  install(TARGETS _kinematics LIBRARY DESTINATION ${CATKIN_PACKAGE_PYTHON_DESTINATION})
  install(DIRECTORY configs launch urdf DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION}
    PATTERN telemoma_node EXCLUDE)
  install(PROGRAMS launch/telemoma_node DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
else()
  install(TARGETS _kinematics LIBRARY DESTINATION telemoma)
endif()
