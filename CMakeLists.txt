cmake_minimum_required(VERSION 3.18)
project(telemoma_cpp LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

find_package(Python 3.8 REQUIRED COMPONENTS Interpreter Development.Module)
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
pybind11_add_module(_kinematics MODULE ${TELEMOMA_CPP_SOURCES})
target_include_directories(_kinematics PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src/telemoma_cpp
  ${orocos_kdl_INCLUDE_DIRS} ${urdfdom_INCLUDE_DIRS} ${urdfdom_headers_INCLUDE_DIRS} ${console_bridge_INCLUDE_DIRS})
target_link_libraries(_kinematics PRIVATE Eigen3::Eigen ${orocos_kdl_LIBRARIES} ${urdfdom_LIBRARIES}
  ${console_bridge_LIBRARIES})
target_compile_options(_kinematics PRIVATE -O3 -Wall -Wextra)
# Eigen vectorisation without tying the binary to the build machine's CPU.
target_compile_definitions(_kinematics PRIVATE EIGEN_NO_DEBUG)
install(TARGETS _kinematics LIBRARY DESTINATION telemoma)
