cmake_minimum_required(VERSION 3.18)
project(capscatter VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

# Layout promised by the README: build/lib/libcapscatter.so and build/bin/capscatter.
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

option(CAPSCATTER_BUILD_TESTS "Build the GoogleTest suite" ON)

# OpenMesh first and in CONFIG mode: CGAL puts its own FindOpenMesh.cmake on the module path.
find_package(OpenMesh CONFIG REQUIRED)
find_package(CGAL REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(TBB REQUIRED)

add_subdirectory(native)

if(CAPSCATTER_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests/native)
endif()

# The sanitizer build of scripts/test_hostile.sh (clang, ASan + UBSan) adds the fuzz targets
# and leaves the add-on's bundled library alone.
option(CAPSCATTER_SANITIZE_BUILD "Sanitizer build: fuzz targets, no add-on" OFF)
if(CAPSCATTER_SANITIZE_BUILD)
  add_subdirectory(tests/fuzz)
else()
  add_subdirectory(addon)
endif()
