# The Blender add-on (issue 4):
#  - copies libcapscatter.so into addon/capacity_scatter/lib/ so the add-on runs from the tree;
#  - stages and zips an installable add-on: build/dist/capacity_scatter-<version>.zip holding a
#    folder capacity_scatter/ with the Python modules, blender_manifest.toml and lib/: the .so,
#    the libraries it needs beyond glibc/libstdc++/libgcc_s (TBB, GMP; bundle_runtime.sh) and
#    their licences. Install it with Preferences > Add-ons > Install (3.4) or as an extension
#    from disk (4.2+).
set(ADDON_SRC ${CMAKE_CURRENT_SOURCE_DIR}/capacity_scatter)
set(ADDON_DIST ${CMAKE_BINARY_DIR}/dist)
set(ADDON_STAGE ${ADDON_DIST}/stage)
set(ADDON_ZIP ${ADDON_DIST}/capacity_scatter-${PROJECT_VERSION}.zip)
file(GLOB ADDON_PY CONFIGURE_DEPENDS ${ADDON_SRC}/*.py)
set(ADDON_FILES ${ADDON_PY} ${ADDON_SRC}/blender_manifest.toml)
set(BUNDLE_RUNTIME ${CMAKE_CURRENT_SOURCE_DIR}/bundle_runtime.sh)
set(BUNDLE_DEPS ${BUNDLE_RUNTIME} ${CMAKE_CURRENT_SOURCE_DIR}/system_libs.txt)

# Copy then rename: a Blender that has the old library loaded keeps its (unlinked) file instead
# of seeing the mapped code rewritten under it (which crashes or hangs it).
add_custom_target(addon_lib ALL
  COMMAND ${CMAKE_COMMAND} -E make_directory ${ADDON_SRC}/lib
  COMMAND ${CMAKE_COMMAND} -E copy $<TARGET_FILE:capscatter>
          ${ADDON_SRC}/lib/$<TARGET_FILE_NAME:capscatter>.tmp
  COMMAND ${CMAKE_COMMAND} -E rename ${ADDON_SRC}/lib/$<TARGET_FILE_NAME:capscatter>.tmp
          ${ADDON_SRC}/lib/$<TARGET_FILE_NAME:capscatter>
  COMMAND ${BUNDLE_RUNTIME} $<TARGET_FILE:capscatter> ${ADDON_SRC}/lib
  DEPENDS capscatter ${BUNDLE_DEPS}
  COMMENT "Copying libcapscatter into the add-on folder")

add_custom_command(
  OUTPUT ${ADDON_ZIP}
  COMMAND ${CMAKE_COMMAND} -E remove_directory ${ADDON_STAGE}
  COMMAND ${CMAKE_COMMAND} -E make_directory ${ADDON_STAGE}/capacity_scatter/lib
  COMMAND ${CMAKE_COMMAND} -E copy ${ADDON_FILES} ${ADDON_STAGE}/capacity_scatter/
  COMMAND ${CMAKE_COMMAND} -E copy $<TARGET_FILE:capscatter> ${ADDON_STAGE}/capacity_scatter/lib/
  COMMAND ${BUNDLE_RUNTIME} $<TARGET_FILE:capscatter> ${ADDON_STAGE}/capacity_scatter/lib
  COMMAND ${CMAKE_COMMAND} -E remove -f ${ADDON_ZIP}
  COMMAND ${CMAKE_COMMAND} -E chdir ${ADDON_STAGE}
          ${CMAKE_COMMAND} -E tar cf ${ADDON_ZIP} --format=zip capacity_scatter
  DEPENDS ${ADDON_FILES} ${BUNDLE_DEPS} capscatter
  COMMENT "Packing the add-on: ${ADDON_ZIP}"
  VERBATIM)
add_custom_target(addon_zip ALL DEPENDS ${ADDON_ZIP})
