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
# URDF -> KDL conversion lives in this project.
find_package(urdfdom REQUIRED)
find_package(urdfdom_headers REQUIRED)

file(GLOB TELEMOMA_CPP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/telemoma_cpp/*.cpp)
pybind11_add_module(_kinematics MODULE ${TELEMOMA_CPP_SOURCES})
target_include_directories(_kinematics PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src/telemoma_cpp
  ${orocos_kdl_INCLUDE_DIRS} ${urdfdom_INCLUDE_DIRS} ${urdfdom_headers_INCLUDE_DIRS})
target_link_libraries(_kinematics PRIVATE Eigen3::Eigen ${orocos_kdl_LIBRARIES} ${urdfdom_LIBRARIES})
target_compile_options(_kinematics PRIVATE -O3 -Wall -Wextra)
install(TARGETS _kinematics LIBRARY DESTINATION telemoma)
