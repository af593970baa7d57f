# Installation, as cluster nodes need it (docs/scale.md "Installing"):
#   cmake --install build/release --prefix P
# puts bendray in P/bin, its image module in P/lib/bendray and the scripts it runs at run time (the charts of `sweep` and
# `profile`) in P/share/bendray, where the installed binary finds them
# (src/analysis/python_tools.h). `cpack --config build/release/CPackConfig.cmake` packs
# the same tree as a .tar.gz.
include(GNUInstallDirs)
install(TARGETS bendray RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
# The image module (src/image/image_module.h) where the installed binary looks for it:
# ../lib/bendray/ from its folder.
install(TARGETS bendray_image_io LIBRARY DESTINATION lib/bendray)
install(PROGRAMS ${CMAKE_SOURCE_DIR}/tools/plot_sweep.py ${CMAKE_SOURCE_DIR}/tools/plot_profile.py
        DESTINATION ${CMAKE_INSTALL_DATADIR}/bendray)
install(FILES ${CMAKE_SOURCE_DIR}/docs/scale.md DESTINATION ${CMAKE_INSTALL_DOCDIR})

set(CPACK_PACKAGE_NAME bendray)
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "bendray: light in curved spacetime")
set(CPACK_GENERATOR TGZ)
set(CPACK_PACKAGE_FILE_NAME bendray-${PROJECT_VERSION}-${CMAKE_SYSTEM_NAME}-${CMAKE_SYSTEM_PROCESSOR})
include(CPack)

# The tests of the installed tree and of a real one-node Slurm cluster (tests/slurm):
# GoogleTest suites Install.* and Slurm.*, told where the build tree and its sources are.
if(BENDRAY_BUILD_TESTS)
  bendray_add_test_module(slurm)
  if(TARGET test_slurm)
    target_compile_definitions(test_slurm PRIVATE BENDRAY_BUILD_DIR="${CMAKE_BINARY_DIR}"
                               BENDRAY_CMAKE_COMMAND="${CMAKE_COMMAND}")
  endif()
endif()
