cmake_minimum_required(VERSION 3.22)
project(vgc LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

option(VGC_BUILD_TESTS "Build the C++ tests (ctest)" ON)
option(VGC_BUILD_PYTHON "Build the _core Python module" OFF)
option(VGC_BUILD_BENCHMARKS "Build the C++ benchmarks (benchmarks/*.cpp)" OFF)
option(VGC_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)

if(VGC_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
  # Eigen switches to its own aligned malloc under ASan, but the prebuilt KDL and OMPL do not:
  # shared template instantiations then free memory the other side allocated. ASan's malloc is
  # 16-byte aligned on x86-64, so keep Eigen's allocation the same as the libraries'.
  add_compile_definitions(EIGEN_MALLOC_ALREADY_ALIGNED=1)
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(orocos_kdl REQUIRED)
find_package(fcl REQUIRED)
find_package(ompl REQUIRED)
find_package(Boost REQUIRED CONFIG COMPONENTS serialization filesystem system)
find_package(PkgConfig REQUIRED)
pkg_check_modules(URDFDOM REQUIRED IMPORTED_TARGET urdfdom)
pkg_check_modules(TINYXML2 REQUIRED IMPORTED_TARGET tinyxml2)
pkg_check_modules(IPOPT REQUIRED IMPORTED_TARGET ipopt)
# SuiteSparse's AMD ordering and LDL factorisation solve Ipopt's linear systems (ipopt_linear_solver.hpp).
find_path(SUITESPARSE_INCLUDE_DIR ldl.h PATH_SUFFIXES suitesparse REQUIRED)
find_library(AMD_LIBRARY amd REQUIRED)
find_library(LDL_LIBRARY ldl REQUIRED)

add_library(vgc_core STATIC
  cpp/src/geometry.cpp
  cpp/src/robot_model.cpp
  cpp/src/kinematics.cpp
  cpp/src/inverse_kinematics.cpp
  cpp/src/collision.cpp
  cpp/src/trajectory_check.cpp
  cpp/src/ipopt_linear_solver.cpp
  cpp/src/ipopt_clock.cpp
  cpp/src/trajopt.cpp
  cpp/src/rrt_connect.cpp
  cpp/src/dynamic_domain_rrt_connect.cpp
)
target_include_directories(vgc_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/cpp/include ${orocos_kdl_INCLUDE_DIRS}
                                           ${OMPL_INCLUDE_DIRS})
target_include_directories(vgc_core PRIVATE ${SUITESPARSE_INCLUDE_DIR})
target_link_libraries(vgc_core PUBLIC Eigen3::Eigen ${orocos_kdl_LIBRARIES} fcl PkgConfig::URDFDOM PkgConfig::TINYXML2
                      PkgConfig::IPOPT ${OMPL_LIBRARIES} Boost::serialization Boost::filesystem Boost::system ${AMD_LIBRARY} ${LDL_LIBRARY} ${CMAKE_DL_LIBS})
target_compile_options(vgc_core PRIVATE -Wall -Wextra)

# Paths the tests and benchmarks read: the shipped robot model and the read-only shared material.
set(VGC_DATA_DIR ${CMAKE_CURRENT_SOURCE_DIR}/python/vgc/data)
set(VGC_SHARED_DIR ${CMAKE_CURRENT_SOURCE_DIR}/../shared)

if(VGC_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests/cpp)
endif()

if(VGC_BUILD_BENCHMARKS)
  add_executable(ipopt_iteration benchmarks/ipopt_iteration.cpp)
  target_include_directories(ipopt_iteration PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/cpp/src)
  target_link_libraries(ipopt_iteration PRIVATE vgc_core)
endif()


if(VGC_BUILD_PYTHON)
  find_package(Python 3.9 REQUIRED COMPONENTS Interpreter Development.Module)
  find_package(pybind11 2.12 CONFIG REQUIRED)
  pybind11_add_module(_core cpp/bindings/module.cpp)
  target_link_libraries(_core PRIVATE vgc_core)
  install(TARGETS _core DESTINATION vgc)
endif()
