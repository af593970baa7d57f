cmake_minimum_required(VERSION 3.25)
project(bendray VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release)
endif()

option(BENDRAY_BUILD_TESTS "Build the GoogleTest suites" ON)
option(BENDRAY_BUILD_BENCHMARKS "Build the Google Benchmark kernels" ON)
option(BENDRAY_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)

# --- dependencies (Debian 12 packages; nothing is downloaded) -------------------------
find_package(embree 3 CONFIG REQUIRED)
find_package(TBB CONFIG REQUIRED)
find_package(glm CONFIG REQUIRED)
find_package(OpenImageIO CONFIG REQUIRED)
find_package(assimp CONFIG REQUIRED)
find_package(tomlplusplus CONFIG REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
find_package(fmt CONFIG REQUIRED)
find_package(nlohmann_json 3 CONFIG REQUIRED)
find_package(Threads REQUIRED)

# OpenImageIO's exported target names /usr/include/opencv4 as an include directory even
# though nothing of OpenCV is needed to use it; drop directories that do not exist so
# configuring works without libopencv-dev.
foreach(prop INTERFACE_INCLUDE_DIRECTORIES INTERFACE_SYSTEM_INCLUDE_DIRECTORIES)
  get_target_property(_dirs OpenImageIO::OpenImageIO ${prop})
  if(_dirs)
    set(_kept "")
    foreach(d IN LISTS _dirs)
      if(EXISTS "${d}")
        list(APPEND _kept "${d}")
      endif()
    endforeach()
    set_target_properties(OpenImageIO::OpenImageIO PROPERTIES ${prop} "${_kept}")
  endif()
endforeach()

set(BENDRAY_WARNINGS -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion)
if(BENDRAY_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

# --- the engine -------------------------------------------------------------------------
set(BENDRAY_MODULES core spacetime geodesic scene image cpu analysis)
set(BENDRAY_ENGINE_SOURCES "")
foreach(m IN LISTS BENDRAY_MODULES)
  file(GLOB _src CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/${m}/*.cpp)
  list(APPEND BENDRAY_ENGINE_SOURCES ${_src})
endforeach()

add_library(bendray_engine STATIC ${BENDRAY_ENGINE_SOURCES})
target_include_directories(bendray_engine PUBLIC ${CMAKE_SOURCE_DIR}/src ${CMAKE_SOURCE_DIR}/kernels)
target_compile_options(bendray_engine PRIVATE ${BENDRAY_WARNINGS})
target_compile_definitions(bendray_engine PUBLIC BENDRAY_VERSION="${PROJECT_VERSION}"
  GLM_FORCE_XYZW_ONLY GLM_ENABLE_EXPERIMENTAL)
target_link_libraries(bendray_engine PUBLIC embree TBB::tbb glm::glm OpenImageIO::OpenImageIO
  assimp::assimp tomlplusplus::tomlplusplus fmt::fmt nlohmann_json::nlohmann_json Threads::Threads)

# --- the command line -------------------------------------------------------------------
file(GLOB BENDRAY_APP_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/app/*.cpp)
add_executable(bendray ${BENDRAY_APP_SOURCES})
target_compile_options(bendray PRIVATE ${BENDRAY_WARNINGS})
target_link_libraries(bendray PRIVATE bendray_engine CLI11::CLI11)

# --- tests ------------------------------------------------------------------------------
if(BENDRAY_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  set(BENDRAY_TEST_MODULES core spacetime geodesic scene image cpu analysis)
  foreach(m IN LISTS BENDRAY_TEST_MODULES)
    file(GLOB _tsrc CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tests/${m}/*.cpp)
    if(_tsrc)
      add_executable(test_${m} ${_tsrc})
      target_compile_options(test_${m} PRIVATE ${BENDRAY_WARNINGS})
      target_include_directories(test_${m} PRIVATE ${CMAKE_SOURCE_DIR}/tests)
      target_compile_definitions(test_${m} PRIVATE
        BENDRAY_SOURCE_DIR="${CMAKE_SOURCE_DIR}" BENDRAY_BINARY="$<TARGET_FILE:bendray>")
      target_link_libraries(test_${m} PRIVATE bendray_engine GTest::gtest_main)
      add_dependencies(test_${m} bendray)
      gtest_discover_tests(test_${m} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
    endif()
  endforeach()
  # Command-line tests drive the real executable.
  file(GLOB _clisrc CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tests/cli/*.cpp)
  if(_clisrc)
    add_executable(test_cli ${_clisrc})
    target_include_directories(test_cli PRIVATE ${CMAKE_SOURCE_DIR}/tests)
    target_compile_definitions(test_cli PRIVATE
      BENDRAY_SOURCE_DIR="${CMAKE_SOURCE_DIR}" BENDRAY_BINARY="$<TARGET_FILE:bendray>")
    target_link_libraries(test_cli PRIVATE bendray_engine GTest::gtest_main)
    add_dependencies(test_cli bendray)
    gtest_discover_tests(test_cli DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
  endif()
endif()

# --- benchmarks (not part of ctest) -----------------------------------------------------
if(BENDRAY_BUILD_BENCHMARKS)
  find_package(benchmark CONFIG QUIET)
  file(GLOB _bsrc CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tests/benchmarks/*.cpp)
  if(benchmark_FOUND AND _bsrc)
    add_executable(bendray_bench ${_bsrc})
    target_link_libraries(bendray_bench PRIVATE bendray_engine benchmark::benchmark)
  endif()
endif()

# --- Vulkan backend (issue 4) -------------------------------------------------------------
# Kernels compiled to SPIR-V at build time and embedded as C arrays: render.comp in fp32
# (-DBR_FP32) and fp64, probe.comp in fp64.
find_package(Vulkan REQUIRED COMPONENTS glslangValidator)
set(BENDRAY_KERNEL_DIR ${CMAKE_SOURCE_DIR}/kernels)
set(BENDRAY_SPV_DIR ${CMAKE_BINARY_DIR}/generated/kernels)
file(MAKE_DIRECTORY ${BENDRAY_SPV_DIR})
file(GLOB BENDRAY_KERNEL_HEADERS CONFIGURE_DEPENDS ${BENDRAY_KERNEL_DIR}/shared/*.h)
set(BENDRAY_SPV_HEADERS "")
foreach(variant "render_fp32;render.comp;kRenderFp32Spv;-DBR_FP32"
                "render_fp64;render.comp;kRenderFp64Spv;"
                "probe_fp64;probe.comp;kProbeFp64Spv;")
  list(GET variant 0 _name)
  list(GET variant 1 _source)
  list(GET variant 2 _symbol)
  list(GET variant 3 _define)
  set(_out ${BENDRAY_SPV_DIR}/${_name}.spv.h)
  add_custom_command(OUTPUT ${_out}
    COMMAND Vulkan::glslangValidator -V --target-env vulkan1.2 ${_define} -I${BENDRAY_KERNEL_DIR}
            --vn ${_symbol} -o ${_out} ${BENDRAY_KERNEL_DIR}/${_source}
    DEPENDS ${BENDRAY_KERNEL_DIR}/${_source} ${BENDRAY_KERNEL_HEADERS}
    COMMENT "glslang: ${_source} -> ${_name}.spv.h" VERBATIM)
  list(APPEND BENDRAY_SPV_HEADERS ${_out})
endforeach()
add_custom_target(bendray_kernels DEPENDS ${BENDRAY_SPV_HEADERS})
file(GLOB BENDRAY_VULKAN_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/vulkan/*.cpp)
target_sources(bendray_engine PRIVATE ${BENDRAY_VULKAN_SOURCES})
add_dependencies(bendray_engine bendray_kernels)
target_include_directories(bendray_engine PRIVATE ${BENDRAY_SPV_DIR})
target_link_libraries(bendray_engine PUBLIC Vulkan::Vulkan)
if(BENDRAY_BUILD_TESTS)
  file(GLOB _vktsrc CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tests/vulkan/*.cpp)
  if(_vktsrc)
    add_executable(test_vulkan ${_vktsrc})
    target_compile_options(test_vulkan PRIVATE ${BENDRAY_WARNINGS})
    target_include_directories(test_vulkan PRIVATE ${CMAKE_SOURCE_DIR}/tests)
    target_compile_definitions(test_vulkan PRIVATE
      BENDRAY_SOURCE_DIR="${CMAKE_SOURCE_DIR}" BENDRAY_BINARY="$<TARGET_FILE:bendray>")
    target_link_libraries(test_vulkan PRIVATE bendray_engine GTest::gtest_main)
    add_dependencies(test_vulkan bendray)
    gtest_discover_tests(test_vulkan DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
  endif()
endif()
# --- end of the Vulkan backend ------------------------------------------------------------

# --- stability tests and the optional scene-loader fuzzer (issue 7, docs/stability.md) ----
if(BENDRAY_BUILD_TESTS)
  file(GLOB _stabsrc CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tests/stability/*.cpp)
  if(_stabsrc)
    add_executable(test_stability ${_stabsrc})
    target_compile_options(test_stability PRIVATE ${BENDRAY_WARNINGS})
    target_include_directories(test_stability PRIVATE ${CMAKE_SOURCE_DIR}/tests)
    target_compile_definitions(test_stability PRIVATE
      BENDRAY_SOURCE_DIR="${CMAKE_SOURCE_DIR}" BENDRAY_BINARY="$<TARGET_FILE:bendray>")
    target_link_libraries(test_stability PRIVATE bendray_engine GTest::gtest_main)
    add_dependencies(test_stability bendray)
    gtest_discover_tests(test_stability DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
  endif()
endif()
option(BENDRAY_BUILD_FUZZERS "Build the libFuzzer targets (clang only; see tools/fuzz.sh)" OFF)
if(CMAKE_CXX_COMPILER_ID MATCHES "Clang" AND BENDRAY_BUILD_FUZZERS)
  # The loader's sources only, with toml++ compiled in header-only so the parser is
  # instrumented too (tools/fuzz.sh builds the same target without CMake).
  file(GLOB _fuzzscene CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/scene/*.cpp)
  add_executable(fuzz_scene_loader ${CMAKE_SOURCE_DIR}/tests/fuzz/fuzz_scene_loader.cpp
    ${_fuzzscene} ${CMAKE_SOURCE_DIR}/src/core/error.cpp)
  target_include_directories(fuzz_scene_loader PRIVATE ${CMAKE_SOURCE_DIR}/src ${CMAKE_SOURCE_DIR}/kernels)
  target_compile_definitions(fuzz_scene_loader PRIVATE BENDRAY_VERSION="fuzz" GLM_FORCE_XYZW_ONLY
    GLM_ENABLE_EXPERIMENTAL TOML_HEADER_ONLY=1 TOML_SHARED_LIB=0 "TOML_ASSERT(expr)=static_assert(true)")
  target_compile_options(fuzz_scene_loader PRIVATE -fsanitize=fuzzer,address,undefined
    -fno-sanitize=unreachable -fno-sanitize-recover=undefined -fno-omit-frame-pointer)
  target_link_options(fuzz_scene_loader PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_libraries(fuzz_scene_loader PRIVATE glm::glm fmt::fmt assimp::assimp)
endif()

# --- scene library tests (issue 6): every scene renders; validation scenes' answers ------
if(BENDRAY_BUILD_TESTS)
  file(GLOB _libsrc CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tests/scene_library/*.cpp)
  if(_libsrc)
    add_executable(test_scene_library ${_libsrc})
    target_compile_options(test_scene_library PRIVATE ${BENDRAY_WARNINGS})
    target_include_directories(test_scene_library PRIVATE ${CMAKE_SOURCE_DIR}/tests)
    target_compile_definitions(test_scene_library PRIVATE
      BENDRAY_SOURCE_DIR="${CMAKE_SOURCE_DIR}" BENDRAY_BINARY="$<TARGET_FILE:bendray>")
    target_link_libraries(test_scene_library PRIVATE bendray_engine GTest::gtest_main)
    add_dependencies(test_scene_library bendray)
    gtest_discover_tests(test_scene_library DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
  endif()
endif()
