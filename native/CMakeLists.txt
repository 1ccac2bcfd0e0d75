# libcapscatter: the pipeline mesh -> power diagram -> weight solver -> position relaxation ->
# sampler -> C ABI. Internal code is a static library so tests can reach the C++ functions; the
# shared library exports only the C ABI (src/capi/).
# Sources are grouped by layer (src/base, geometry, diagram, solver, sampling, metrics, capi);
# includes name the layer ("diagram/restricted_power_diagram.h").
file(GLOB_RECURSE CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
list(FILTER CORE_SOURCES EXCLUDE REGEX "/src/capi/")
file(GLOB CAPI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/capi/*.cpp)
file(GLOB CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.cpp)
# Developer aid: leave out sources matching a regex (e.g. a half-written file of a colleague).
set(CAPSCATTER_SKIP_SOURCES "" CACHE STRING "Regex of source files to leave out (development only)")
if(CAPSCATTER_SKIP_SOURCES)
  list(FILTER CORE_SOURCES EXCLUDE REGEX "${CAPSCATTER_SKIP_SOURCES}")
  list(FILTER CAPI_SOURCES EXCLUDE REGEX "${CAPSCATTER_SKIP_SOURCES}")
  list(FILTER CLI_SOURCES EXCLUDE REGEX "${CAPSCATTER_SKIP_SOURCES}")
endif()

add_library(capscatter_core STATIC ${CORE_SOURCES})
target_include_directories(capscatter_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                                  ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(capscatter_core PUBLIC CGAL::CGAL Eigen3::Eigen TBB::tbb TBB::tbbmalloc)
# CGAL's parallel triangulation insertion (power_triangulation.cpp) needs TBB enabled in CGAL.
target_compile_definitions(capscatter_core PUBLIC CGAL_LINKED_WITH_TBB)
target_compile_options(capscatter_core PRIVATE -Wall -Wextra)
set_target_properties(capscatter_core PROPERTIES CXX_VISIBILITY_PRESET hidden
                                                 VISIBILITY_INLINES_HIDDEN ON)

add_library(capscatter SHARED ${CAPI_SOURCES})
target_link_libraries(capscatter PRIVATE capscatter_core)
target_include_directories(capscatter PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_options(capscatter PRIVATE -Wall -Wextra)
set_target_properties(capscatter PROPERTIES CXX_VISIBILITY_PRESET hidden
                                            VISIBILITY_INLINES_HIDDEN ON)
# Keep the static dependencies' symbols out of the dynamic symbol table: the .so exports only
# the capscatter_* C functions, so Blender's own libraries can never clash with ours.
target_link_options(capscatter PRIVATE -Wl,--exclude-libs,ALL)
# RUNPATH $ORIGIN: the add-on ships the TBB and GMP it needs beside it (addon/bundle_runtime.sh),
# found there before the system's; where they are absent (build/lib) the system's are used.
set_target_properties(capscatter PROPERTIES BUILD_RPATH "\$ORIGIN" INSTALL_RPATH "\$ORIGIN")

add_executable(capscatter_cli ${CLI_SOURCES})
set_target_properties(capscatter_cli PROPERTIES OUTPUT_NAME capscatter
                                                BUILD_RPATH "${CMAKE_BINARY_DIR}/lib")
target_link_libraries(capscatter_cli PRIVATE capscatter OpenMeshCore)
target_include_directories(capscatter_cli PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/cli)
target_compile_options(capscatter_cli PRIVATE -Wall -Wextra)
