# hotgauge: diameter gauge for hot rolled sections (two cameras, FFT fusion, Modbus TCP).
cmake_minimum_required(VERSION 3.25)
project(hotgauge VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(HOTGAUGE_BUILD_TESTS "Build the GoogleTest suite" ON)
option(HOTGAUGE_BUILD_BENCH "Build the benchmarks in bench/" ON)
option(HOTGAUGE_WERROR "Treat compiler warnings as errors (CI's normal build)" OFF)
set(HOTGAUGE_SANITIZE "" CACHE STRING "Sanitizer build: '' (none), 'address' (ASan+UBSan) or 'thread' (TSan)")
set_property(CACHE HOTGAUGE_SANITIZE PROPERTY STRINGS "" address thread)

add_compile_options(-Wall -Wextra -Wshadow)
if(HOTGAUGE_WERROR)
  add_compile_options(-Werror)
endif()
add_compile_definitions(HOTGAUGE_VERSION="${PROJECT_VERSION}")
if(HOTGAUGE_SANITIZE STREQUAL "address")
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
elseif(HOTGAUGE_SANITIZE STREQUAL "thread")
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer)
  add_link_options(-fsanitize=thread)
elseif(NOT HOTGAUGE_SANITIZE STREQUAL "")
  message(FATAL_ERROR "HOTGAUGE_SANITIZE must be empty, 'address' or 'thread', not '${HOTGAUGE_SANITIZE}'")
endif()
if(HOTGAUGE_SANITIZE STREQUAL "")
  # RelWithDebInfo defaults to -O2; the renderer and the measurement want vectorised loops.
  string(REPLACE "-O2" "-O3" CMAKE_CXX_FLAGS_RELWITHDEBINFO "${CMAKE_CXX_FLAGS_RELWITHDEBINFO}")
else()
  # Sanitizer builds: -O1 and line tables only, as the sanitizers' documentation suggests. With
  # -O3 -g, ASan+UBSan took 180 s of CPU for edge_model.cpp alone (68 s like this, 38 s unsanitized).
  string(REPLACE "-O2 -g" "-O1 -g1" CMAKE_CXX_FLAGS_RELWITHDEBINFO "${CMAKE_CXX_FLAGS_RELWITHDEBINFO}")
endif()

include(GNUInstallDirs)

find_package(Threads REQUIRED)
find_package(OpenCV 4.6 REQUIRED COMPONENTS core imgproc imgcodecs calib3d videoio ximgproc)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(spdlog REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(YAMLCPP REQUIRED IMPORTED_TARGET yaml-cpp)
pkg_check_modules(MODBUS REQUIRED IMPORTED_TARGET libmodbus)
# FFTW (GPL-2.0-or-later): single-precision transforms and their threads library, for core/fusion.
pkg_check_modules(FFTW3F REQUIRED IMPORTED_TARGET fftw3f)
find_library(FFTW3F_THREADS_LIB fftw3f_threads REQUIRED HINTS ${FFTW3F_LIBRARY_DIRS})

add_subdirectory(core)
target_link_libraries(hotgauge_core PUBLIC ${FFTW3F_THREADS_LIB} PkgConfig::FFTW3F)
add_subdirectory(study)
add_subdirectory(config)
add_subdirectory(io)
add_subdirectory(pipeline)
add_subdirectory(common)
add_subdirectory(tools)
add_subdirectory(daemon)
if(HOTGAUGE_BUILD_BENCH)
  add_subdirectory(bench)
endif()

# ---- cmake --install (docs/operations.md: which file goes where and why). The binaries go by
# install(TARGETS) in daemon/ and tools/; the service files by systemd/install.cmake at install
# time, so `cmake --install --prefix DIR` puts the unit's paths right.
set(HOTGAUGE_SYSCONFDIR "" CACHE PATH
    "Directory of hotgauge/hotgauge.yaml; '' = /etc for the /usr prefix, PREFIX/etc otherwise")
set(HOTGAUGE_SYSTEMD_UNITDIR "" CACHE PATH
    "Directory of hotgauged.service; '' = systemd's (pkg-config) for the /usr prefix, PREFIX/lib/systemd/system otherwise")
pkg_get_variable(HOTGAUGE_PKG_UNITDIR systemd systemdsystemunitdir)
pkg_get_variable(HOTGAUGE_PKG_SYSUSERSDIR systemd sysusersdir)
pkg_get_variable(HOTGAUGE_PKG_TMPFILESDIR systemd tmpfilesdir)
install(CODE "
  set(HOTGAUGE_SOURCE_DIR \"${PROJECT_SOURCE_DIR}\")
  set(HOTGAUGE_BINARY_DIR \"${PROJECT_BINARY_DIR}\")
  set(HOTGAUGE_BINDIR \"${CMAKE_INSTALL_BINDIR}\")
  set(HOTGAUGE_DOCDIR \"${CMAKE_INSTALL_DOCDIR}\")
  set(HOTGAUGE_SYSCONFDIR \"${HOTGAUGE_SYSCONFDIR}\")
  set(HOTGAUGE_SYSTEMD_UNITDIR \"${HOTGAUGE_SYSTEMD_UNITDIR}\")
  set(HOTGAUGE_PKG_UNITDIR \"${HOTGAUGE_PKG_UNITDIR}\")
  set(HOTGAUGE_PKG_SYSUSERSDIR \"${HOTGAUGE_PKG_SYSUSERSDIR}\")
  set(HOTGAUGE_PKG_TMPFILESDIR \"${HOTGAUGE_PKG_TMPFILESDIR}\")")
install(SCRIPT systemd/install.cmake)
install(FILES docs/operations.md systemd/README.md DESTINATION ${CMAKE_INSTALL_DOCDIR})
install(FILES config/hotgauge.yaml DESTINATION ${CMAKE_INSTALL_DOCDIR}/examples)
file(GLOB HOTGAUGE_DROPIN_EXAMPLES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/systemd/*.conf.example)
install(FILES ${HOTGAUGE_DROPIN_EXAMPLES} DESTINATION ${CMAKE_INSTALL_DOCDIR}/examples)

if(HOTGAUGE_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
