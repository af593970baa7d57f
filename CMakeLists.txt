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
# Nothing reads errno after a math call; without it GCC emits sqrt as the bare instruction
# instead of the instruction plus a branch to the library for negative arguments (which
# return NaN either way, and NaN is what the tracer's checks look for).
target_compile_options(bendray_engine PRIVATE $<$<CXX_COMPILER_ID:GNU,Clang>:-fno-math-errno>)
# No multiply-add is fused: the lockstep tracer's AVX-512 clones (which have FMA) must
# round every product as the one-ray code does, bit for bit (src/geodesic/tracer_lanes.cpp).
set(BENDRAY_NO_CONTRACT $<$<CXX_COMPILER_ID:GNU,Clang>:-ffp-contract=off>)
target_compile_options(bendray_engine PRIVATE ${BENDRAY_NO_CONTRACT})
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
# One GoogleTest executable per folder under tests/ (test_<folder>), linking the engine;
# BENDRAY_SOURCE_DIR and BENDRAY_BINARY (the built bendray) are defined for them.
if(BENDRAY_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  function(bendray_add_test_module name)
    file(GLOB _tsrc CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/tests/${name}/*.cpp)
    if(NOT _tsrc)
      return()
    endif()
    add_executable(test_${name} ${_tsrc})
    target_compile_options(test_${name} PRIVATE ${BENDRAY_WARNINGS} ${BENDRAY_NO_CONTRACT})
    target_include_directories(test_${name} PRIVATE ${CMAKE_SOURCE_DIR}/tests)
    target_compile_definitions(test_${name} PRIVATE
      BENDRAY_SOURCE_DIR="${CMAKE_SOURCE_DIR}" BENDRAY_BINARY="$<TARGET_FILE:bendray>")
    target_link_libraries(test_${name} PRIVATE bendray_engine GTest::gtest_main)
    add_dependencies(test_${name} bendray)
    gtest_discover_tests(test_${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
  endfunction()
  foreach(m core spacetime geodesic scene image cpu analysis cli vulkan stability scene_library)
    bendray_add_test_module(${m})
  endforeach()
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
# (-DBR_FP32) and fp64, each also timed (-DBR_CLOCK), probe.comp in fp64.
find_package(Vulkan REQUIRED COMPONENTS glslangValidator)
set(BENDRAY_KERNEL_DIR ${CMAKE_SOURCE_DIR}/kernels)
set(BENDRAY_SPV_DIR ${CMAKE_BINARY_DIR}/generated/kernels)
file(MAKE_DIRECTORY ${BENDRAY_SPV_DIR})
set(BENDRAY_SPV_HEADERS "")
# The timed variants (-DBR_CLOCK, VK_KHR_shader_clock) serve `bendray profile --backend vulkan`.
foreach(variant "render_fp32;render.comp;kRenderFp32Spv;-DBR_FP32"
                "render_fp64;render.comp;kRenderFp64Spv;"
                "render_fp32_clock;render.comp;kRenderFp32ClockSpv;-DBR_FP32,-DBR_CLOCK"
                "render_fp64_clock;render.comp;kRenderFp64ClockSpv;-DBR_CLOCK"
                "probe_fp64;probe.comp;kProbeFp64Spv;")
  list(GET variant 0 _name)
  list(GET variant 1 _source)
  list(GET variant 2 _symbol)
  list(GET variant 3 _define)
  string(REPLACE "," ";" _define "${_define}")
  set(_out ${BENDRAY_SPV_DIR}/${_name}.spv.h)
  # glslang's depfile lists every file the kernel includes (kernels/shared/, the stages
  # in kernels/render/), so a change to any of them rebuilds the SPIR-V.
  add_custom_command(OUTPUT ${_out}
    COMMAND Vulkan::glslangValidator -V --target-env vulkan1.2 ${_define} -I${BENDRAY_KERNEL_DIR}
            --vn ${_symbol} --depfile ${_out}.d -o ${_out} ${BENDRAY_KERNEL_DIR}/${_source}
    DEPENDS ${BENDRAY_KERNEL_DIR}/${_source}
    DEPFILE ${_out}.d
    COMMENT "glslang: ${_source} -> ${_name}.spv.h" VERBATIM)
  list(APPEND BENDRAY_SPV_HEADERS ${_out})
endforeach()
add_custom_target(bendray_kernels DEPENDS ${BENDRAY_SPV_HEADERS})
file(GLOB BENDRAY_VULKAN_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/vulkan/*.cpp)
target_sources(bendray_engine PRIVATE ${BENDRAY_VULKAN_SOURCES})
add_dependencies(bendray_engine bendray_kernels)
target_include_directories(bendray_engine PRIVATE ${BENDRAY_SPV_DIR})
target_link_libraries(bendray_engine PUBLIC Vulkan::Vulkan)
# --- end of the Vulkan backend ------------------------------------------------------------

# --- the optional scene-loader fuzzer (docs/stability.md) --------------------------------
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

