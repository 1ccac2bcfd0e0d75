find_package(GTest REQUIRED)
file(GLOB TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(capscatter_tests ${TEST_SOURCES})
# The C ABI tests call the shared library; the rest reach the C++ functions in the static core.
target_link_libraries(capscatter_tests PRIVATE capscatter capscatter_core GTest::gtest GTest::gtest_main)
target_include_directories(capscatter_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
include(GoogleTest)
gtest_discover_tests(capscatter_tests DISCOVERY_TIMEOUT 60)
