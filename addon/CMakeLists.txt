# Ships libcapscatter.so inside the add-on package (owned by the add-on work, issue 4).
add_custom_target(addon_lib ALL
  COMMAND ${CMAKE_COMMAND} -E make_directory ${CMAKE_CURRENT_SOURCE_DIR}/capacity_scatter/lib
  COMMAND ${CMAKE_COMMAND} -E copy $<TARGET_FILE:capscatter> ${CMAKE_CURRENT_SOURCE_DIR}/capacity_scatter/lib/
  DEPENDS capscatter)
