# Fuzz targets (libFuzzer), built only in the sanitizer build of scripts/test_hostile.sh (clang,
# ASan + UBSan, CAPSCATTER_SANITIZE_BUILD=ON): one per reader of the CLI and one for the C ABI.
set(CLI_DIR ${PROJECT_SOURCE_DIR}/native/cli)
set(READER_SOURCES ${CLI_DIR}/mesh_io.cpp ${CLI_DIR}/ply_io.cpp ${CLI_DIR}/xyz_io.cpp ${CLI_DIR}/input_file.cpp)

# target: file extension, density property ("" = none), which reader
set(FUZZ_READERS
    "off|off||MESH" "obj|obj||MESH" "ply|ply|density|MESH" "stl|stl||MESH" "points|ply||POINTS" "xyz|xyz||XYZ")
foreach(spec ${FUZZ_READERS})
  string(REPLACE "|" ";" parts "${spec}")
  list(GET parts 0 name)
  list(GET parts 1 ext)
  list(GET parts 2 density)
  list(GET parts 3 kind)
  add_executable(fuzz_${name} fuzz_reader.cpp ${READER_SOURCES})
  target_compile_definitions(fuzz_${name} PRIVATE FUZZ_EXTENSION="${ext}" FUZZ_DENSITY="${density}"
                                                  FUZZ_${kind})
  target_include_directories(fuzz_${name} PRIVATE ${CLI_DIR})
  target_link_libraries(fuzz_${name} PRIVATE capscatter OpenMeshCore)
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
endforeach()

add_executable(fuzz_capi fuzz_capi.cpp)
target_link_libraries(fuzz_capi PRIVATE capscatter)
target_link_options(fuzz_capi PRIVATE -fsanitize=fuzzer)
