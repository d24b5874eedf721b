# Installation and packaging (docs/development.md, "Install as a package"):
#   cmake --install build [--prefix DIR]   the program, the backends, the
#       libraries and headers, the Python module and a CMake package:
#       find_package(pemcal CONFIG) gives pemcal::framework, pemcal::imu,
#       pemcal::accgyro, pemcal::magnetometer, pemcal::models, pemcal::optimizers
#       and pemcal::app;
#   (cd build && cpack -G DEB)             a .deb for Debian 12 (prefix /usr).
# Layout under the prefix: bin/pemcal; lib/pemcal/libpemcal_{nlopt,ceres}.so,
# where the program looks for them (bin/../lib/pemcal, optimizers/
# backend_module.h); the static libraries in the platform's library folder;
# include/pemcal/{framework,models,optimizers,apps}/...; the Python module in
# lib/python3/dist-packages/pemcal (Debian's folder for python3 packages).
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

set(pemcal_include_dir ${CMAKE_INSTALL_INCLUDEDIR}/pemcal)
set(pemcal_cmake_dir ${CMAKE_INSTALL_LIBDIR}/cmake/pemcal)
set(pemcal_libraries framework imu accgyro magnetometer models optimizers app)
foreach(name ${pemcal_libraries})
  target_include_directories(pemcal_${name} PUBLIC $<INSTALL_INTERFACE:${pemcal_include_dir}>)
  set_target_properties(pemcal_${name} PROPERTIES EXPORT_NAME ${name})
  list(APPEND pemcal_library_targets pemcal_${name})
endforeach()

install(TARGETS ${pemcal_library_targets} EXPORT pemcalTargets
        ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(TARGETS pemcal RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(TARGETS pemcal_nlopt pemcal_ceres LIBRARY DESTINATION lib/pemcal)
foreach(folder framework models optimizers apps)
  install(DIRECTORY ${PROJECT_SOURCE_DIR}/${folder}/ DESTINATION ${pemcal_include_dir}/${folder}
          FILES_MATCHING PATTERN "*.h")
endforeach()
if(TARGET pemcal_python)
  install(TARGETS pemcal_python LIBRARY DESTINATION lib/python3/dist-packages/pemcal)
  install(FILES ${PROJECT_SOURCE_DIR}/python/pemcal/__init__.py
          DESTINATION lib/python3/dist-packages/pemcal)
endif()

install(EXPORT pemcalTargets NAMESPACE pemcal:: DESTINATION ${pemcal_cmake_dir})
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/pemcalConfig.cmake.in
                              ${PROJECT_BINARY_DIR}/pemcalConfig.cmake
                              INSTALL_DESTINATION ${pemcal_cmake_dir})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/pemcalConfigVersion.cmake
                                 COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/pemcalConfig.cmake ${PROJECT_BINARY_DIR}/pemcalConfigVersion.cmake
        DESTINATION ${pemcal_cmake_dir})

set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGE_NAME pemcal)
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY
    "Maximum-likelihood calibration of inertial sensors (EKF prediction-error likelihood)")
set(CPACK_PACKAGE_CONTACT "pemcal")
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
# The shared libraries' packages from dpkg-shlibdeps (Debian: dpkg-dev), and
# what the Python module imports.
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
set(CPACK_DEBIAN_PACKAGE_DEPENDS "python3-numpy")
set(CPACK_DEBIAN_PACKAGE_SECTION science)
include(CPack)
