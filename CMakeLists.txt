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
find_package(OpenEXR CONFIG REQUIRED)
find_package(PNG REQUIRED)
find_package(assimp CONFIG REQUIRED)
find_package(tomlplusplus CONFIG REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
find_package(fmt CONFIG REQUIRED)
find_package(nlohmann_json 3 CONFIG REQUIRED)
find_package(Threads REQUIRED)
find_package(Vulkan REQUIRED COMPONENTS glslangValidator)
find_package(glfw3 3.3 CONFIG REQUIRED)
# Dear ImGui as Debian's libimgui-dev ships it: a static library with the GLFW and Vulkan
# backends compiled in, and stb's rectangle packer and font rasteriser from libstb.
find_path(BENDRAY_IMGUI_INCLUDE imgui.h PATH_SUFFIXES imgui REQUIRED)
find_library(BENDRAY_IMGUI_LIBRARY imgui REQUIRED)
find_library(BENDRAY_STB_LIBRARY stb REQUIRED)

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

# --- the engine: one library per module, bottom to top ----------------------------------
# docs/architecture.md draws the graph. A module may include its own headers, those of the
# modules it DEPENDS on (directly or through them) and kernels/shared/; the layering check
# (cmake/check_layering.cmake) runs before every build and fails it on any other include.
# Nothing reads errno after a math call; without it GCC emits sqrt as the bare instruction
# instead of the instruction plus a branch to the library for negative arguments (which
# return NaN either way, and NaN is what the tracer's checks look for).
set(BENDRAY_NO_ERRNO $<$<CXX_COMPILER_ID:GNU,Clang>:-fno-math-errno>)
# No multiply-add is fused: the lockstep tracer's AVX-512 clones (which have FMA) must
# round every product as the one-ray code does, bit for bit (src/geodesic/tracer_lanes.cpp).
set(BENDRAY_NO_CONTRACT $<$<CXX_COMPILER_ID:GNU,Clang>:-ffp-contract=off>)
set(BENDRAY_LAYERS "")
macro(bendray_add_module name)
  cmake_parse_arguments(_mod "" "" "DEPENDS;LIBS" ${ARGN})
  file(GLOB _src CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/${name}/*.cpp)
  add_library(bendray_${name} STATIC ${_src})
  target_include_directories(bendray_${name} PUBLIC ${CMAKE_SOURCE_DIR}/src ${CMAKE_SOURCE_DIR}/kernels)
  target_compile_options(bendray_${name} PRIVATE ${BENDRAY_WARNINGS} ${BENDRAY_NO_ERRNO} ${BENDRAY_NO_CONTRACT})
  target_compile_definitions(bendray_${name} PUBLIC BENDRAY_VERSION="${PROJECT_VERSION}"
    GLM_FORCE_XYZW_ONLY GLM_ENABLE_EXPERIMENTAL)
  foreach(_dep IN LISTS _mod_DEPENDS)
    target_link_libraries(bendray_${name} PUBLIC bendray_${_dep})
  endforeach()
  target_link_libraries(bendray_${name} PUBLIC ${_mod_LIBS})
  add_dependencies(bendray_${name} bendray_layering)
  string(REPLACE ";" "," _deps "${_mod_DEPENDS}")
  list(APPEND BENDRAY_LAYERS "${name}:${_deps}")
endmacro()

bendray_add_module(core LIBS glm::glm fmt::fmt Threads::Threads)
bendray_add_module(scene DEPENDS core LIBS assimp::assimp)
bendray_add_module(spacetime DEPENDS scene)
bendray_add_module(geodesic DEPENDS spacetime)
# Films are written and read with OpenEXR and libpng; OpenImageIO (skies, JPEG) is in
# the image module below, loaded with dlopen (src/image/image_module.h).
bendray_add_module(image DEPENDS geodesic LIBS ${CMAKE_DL_LIBS})
target_link_libraries(bendray_image PRIVATE OpenEXR::OpenEXR PNG::PNG)
bendray_add_module(render DEPENDS image)
bendray_add_module(loader DEPENDS image LIBS tomlplusplus::tomlplusplus)
bendray_add_module(cpu DEPENDS render LIBS embree TBB::tbb)
# The Vulkan module's kernels are compiled below (bendray_kernels).
bendray_add_module(vulkan DEPENDS render LIBS embree Vulkan::Vulkan)
# GCC 12's SLP vectorizer folds the hi/lo split of gpu_scene_builder.cpp (lo = float(x -
# double(float(x)))) to lo = 0 at -O3 once the packing loop is vectorized, halving the
# precision of every mass frame (caught by GpuSceneBuilder.MassesHoldCentre... and
# KernelProbe.*); the packing runs once a scene, so the file is built without it.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  set_source_files_properties(src/vulkan/gpu_scene_builder.cpp PROPERTIES COMPILE_OPTIONS
    -fno-tree-slp-vectorize)
endif()
bendray_add_module(analysis DEPENDS loader cpu vulkan LIBS nlohmann_json::nlohmann_json TBB::tbb)
# `bendray view` (docs/viewer.md): the window, its swapchain and the render loop; the
# comparison with the CPU reference is analysis's (compare) and cpu's.
bendray_add_module(viewer DEPENDS loader vulkan analysis LIBS ${BENDRAY_IMGUI_LIBRARY} ${BENDRAY_STB_LIBRARY} glfw)
target_include_directories(bendray_viewer SYSTEM PRIVATE ${BENDRAY_IMGUI_INCLUDE})
# The graph as declared above, the layering check's input (app, the top, may include all).
list(APPEND BENDRAY_LAYERS "app:analysis,viewer")
list(JOIN BENDRAY_LAYERS "|" BENDRAY_GRAPH)
add_custom_target(bendray_layering
  COMMAND ${CMAKE_COMMAND} "-DGRAPH=${BENDRAY_GRAPH}" -DSOURCE_DIR=${CMAKE_SOURCE_DIR}/src
          -P ${CMAKE_SOURCE_DIR}/cmake/check_layering.cmake
  COMMENT "Checking the module layering of src/" VERBATIM)
# Everything below the command line, for the tests and benchmarks.
add_library(bendray_engine INTERFACE)
target_link_libraries(bendray_engine INTERFACE bendray_analysis bendray_viewer)

# The build's identity (src/core/build_id.h): a hash of the sources, recomputed at every
# build and recompiled only when it changes.
set(BENDRAY_BUILD_ID_SOURCE ${CMAKE_BINARY_DIR}/generated/build_id.cpp)
add_custom_target(bendray_build_id
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${CMAKE_SOURCE_DIR} -DOUT=${BENDRAY_BUILD_ID_SOURCE}
          -P ${CMAKE_SOURCE_DIR}/cmake/build_id.cmake
  BYPRODUCTS ${BENDRAY_BUILD_ID_SOURCE} VERBATIM)
target_sources(bendray_core PRIVATE ${BENDRAY_BUILD_ID_SOURCE})
add_dependencies(bendray_core bendray_build_id)

# The image module (src/image/image_module.h): everything that touches OpenImageIO (skies,
# JPEG), in a shared module the programs load with dlopen when they first need it, so that
# a command which needs neither starts without OpenImageIO's ~260 libraries (films are
# written with OpenEXR and libpng, which load in milliseconds). It carries its own copies
# of the two core files it uses and lies next to the programs.
file(GLOB BENDRAY_IMAGE_MODULE_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/image/oiio/*.cpp)
add_library(bendray_image_io MODULE ${BENDRAY_IMAGE_MODULE_SOURCES}
  ${CMAKE_SOURCE_DIR}/src/core/error.cpp ${CMAKE_SOURCE_DIR}/src/core/atomic_file.cpp)
set_target_properties(bendray_image_io PROPERTIES PREFIX "" LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
target_include_directories(bendray_image_io PRIVATE ${CMAKE_SOURCE_DIR}/src ${CMAKE_SOURCE_DIR}/kernels)
target_compile_options(bendray_image_io PRIVATE ${BENDRAY_WARNINGS})
target_compile_definitions(bendray_image_io PRIVATE GLM_FORCE_XYZW_ONLY GLM_ENABLE_EXPERIMENTAL)
target_link_libraries(bendray_image_io PRIVATE OpenImageIO::OpenImageIO glm::glm fmt::fmt)
target_link_options(bendray_image_io PRIVATE -Wl,--no-undefined)
add_dependencies(bendray_image bendray_image_io)

# --- the command line -------------------------------------------------------------------
file(GLOB BENDRAY_APP_SOURCES CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/app/*.cpp)
add_executable(bendray ${BENDRAY_APP_SOURCES})
target_compile_options(bendray PRIVATE ${BENDRAY_WARNINGS})
target_link_libraries(bendray PRIVATE bendray_analysis bendray_viewer CLI11::CLI11)
# `bendray info` prints the OpenImageIO version it was built against (a header's macro;
# nothing of the library is linked).
target_include_directories(bendray SYSTEM PRIVATE
  $<TARGET_PROPERTY:OpenImageIO::OpenImageIO,INTERFACE_INCLUDE_DIRECTORIES>)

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
    # Tests write and inspect images with OpenImageIO directly.
    target_link_libraries(test_${name} PRIVATE bendray_engine OpenImageIO::OpenImageIO GTest::gtest_main)
    add_dependencies(test_${name} bendray)
    if(name STREQUAL "viewer")
      # The HUD's layout is checked with ImGui itself (tests/viewer/hud_test.cpp).
      target_include_directories(test_${name} SYSTEM PRIVATE ${BENDRAY_IMGUI_INCLUDE})
      # The window tests each start an X server (Xvfb) of their own; they run one at a time,
      # since two servers starting and stopping side by side have left a viewer unable to
      # open its display (docs/viewer.md, "Tests").
      gtest_discover_tests(test_${name} DISCOVERY_TIMEOUT 60 TEST_FILTER "ViewerWindow.*"
        PROPERTIES TIMEOUT 600 RESOURCE_LOCK bendray_x_server)
      gtest_discover_tests(test_${name} DISCOVERY_TIMEOUT 60 TEST_FILTER "-ViewerWindow.*"
        PROPERTIES TIMEOUT 600)
    else()
      gtest_discover_tests(test_${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 600)
    endif()
  endfunction()
  foreach(m core spacetime geodesic scene loader image cpu analysis cli vulkan stability scene_library viewer)
    bendray_add_test_module(${m})
  endforeach()
  # The module layering (cmake/check_layering.cmake, also run before every build), and a
  # test that the check refuses a forbidden include.
  add_test(NAME Layering.SourcesFollowTheModuleGraph
    COMMAND ${CMAKE_COMMAND} "-DGRAPH=${BENDRAY_GRAPH}" -DSOURCE_DIR=${CMAKE_SOURCE_DIR}/src
            -P ${CMAKE_SOURCE_DIR}/cmake/check_layering.cmake)
  add_test(NAME Layering.ForbiddenIncludeFailsTheCheck
    COMMAND ${CMAKE_COMMAND} "-DGRAPH=${BENDRAY_GRAPH}" -DSOURCE_DIR=${CMAKE_SOURCE_DIR}/src
            -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR} -P ${CMAKE_SOURCE_DIR}/cmake/test_layering_rejects.cmake)
  # Every header of kernels/shared/ is included by C++ and by a kernel
  # (cmake/check_shared_kernels.cmake), and the check refuses a tree where a header has one
  # side only (tests/kernels/one_sided).
  add_test(NAME SharedKernels.EveryHeaderIsIncludedByBothSides
    COMMAND ${CMAKE_COMMAND} -DROOT=${CMAKE_SOURCE_DIR} -P ${CMAKE_SOURCE_DIR}/cmake/check_shared_kernels.cmake)
  add_test(NAME SharedKernels.AOneSidedHeaderFailsTheCheck
    COMMAND ${CMAKE_COMMAND} -DROOT=${CMAKE_SOURCE_DIR}/tests/kernels/one_sided
            -P ${CMAKE_SOURCE_DIR}/cmake/check_shared_kernels.cmake)
  set_tests_properties(SharedKernels.AOneSidedHeaderFailsTheCheck PROPERTIES PASS_REGULAR_EXPRESSION
    "cpp_only.h is included by no kernel.*kernel_only.h is included by no C\\+\\+ source.*2 missing side")
  # bendray's redshift and Page-Thorne intensity against Gyoto's PageThorneDisk, per pixel of
  # scenes/bench/kerr_disk_page_thorne.toml at 24x24 (tools/gyoto_compare.py --emission,
  # docs/physics.md "Against Gyoto: redshift and Page-Thorne flux"; Gyoto comes from
  # tools/setup.sh, and its absence fails the test), and the same check refusing a Gyoto
  # given a spin 0.01 too large (g p99 3.4e-3, intensity median 1.3e-2).
  set(BENDRAY_GYOTO_EMISSION /usr/bin/python3 ${CMAKE_SOURCE_DIR}/tools/gyoto_compare.py --emission
      --no-install --resolution 24 --threads 2 --bendray $<TARGET_FILE:bendray>)
  add_test(NAME Gyoto.RedshiftAndPageThorneIntensityMatchPerPixel
    COMMAND ${BENDRAY_GYOTO_EMISSION} --out ${CMAKE_CURRENT_BINARY_DIR}/gyoto_emission)
  add_test(NAME Gyoto.AWrongSpinFailsTheEmissionCheck
    COMMAND ${BENDRAY_GYOTO_EMISSION} --gyoto rkf78@1e-9 --gyoto-spin-offset 0.01
            --out ${CMAKE_CURRENT_BINARY_DIR}/gyoto_emission_wrong_spin)
  set_tests_properties(Gyoto.RedshiftAndPageThorneIntensityMatchPerPixel Gyoto.AWrongSpinFailsTheEmissionCheck
    PROPERTIES TIMEOUT 120)
  set_tests_properties(Gyoto.AWrongSpinFailsTheEmissionCheck PROPERTIES PASS_REGULAR_EXPRESSION
    "FAIL: Gyoto rkf78@1e-09: redshift relative difference p99 [0-9.e+-]+ exceeds 0.001.*FAIL: Gyoto rkf78@1e-09: intensity relative difference p50 [0-9.e+-]+ exceeds 0.0001")
  # Every C++ file follows .clang-format (cmake/check_format.cmake), and the check refuses a
  # file that it would change (tests/format/misformatted.cpp).
  find_program(BENDRAY_CLANG_FORMAT NAMES clang-format clang-format-14 REQUIRED)
  add_test(NAME Format.SourcesFollowClangFormat
    COMMAND ${CMAKE_COMMAND} -DCLANG_FORMAT=${BENDRAY_CLANG_FORMAT} -DSTYLE=${CMAKE_SOURCE_DIR}/.clang-format
            "-DDIRS=${CMAKE_SOURCE_DIR}/src,${CMAKE_SOURCE_DIR}/tests,${CMAKE_SOURCE_DIR}/kernels/shared"
            -DEXCLUDE=/tests/format/ -P ${CMAKE_SOURCE_DIR}/cmake/check_format.cmake)
  add_test(NAME Format.AMisformattedFileFailsTheCheck
    COMMAND ${CMAKE_COMMAND} -DCLANG_FORMAT=${BENDRAY_CLANG_FORMAT} -DSTYLE=${CMAKE_SOURCE_DIR}/.clang-format
            -DDIRS=${CMAKE_SOURCE_DIR}/tests/format -P ${CMAKE_SOURCE_DIR}/cmake/check_format.cmake)
  set_tests_properties(Format.AMisformattedFileFailsTheCheck PROPERTIES PASS_REGULAR_EXPRESSION
    "misformatted.cpp: not formatted.*1 of 1 files need clang-format")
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
# (-DBR_FP32) and fp64, each also timed (-DBR_CLOCK), probe.comp in fp64, the viewer's
# display pass display.comp (fp32).
set(BENDRAY_KERNEL_DIR ${CMAKE_SOURCE_DIR}/kernels)
set(BENDRAY_SPV_DIR ${CMAKE_BINARY_DIR}/generated/kernels)
file(MAKE_DIRECTORY ${BENDRAY_SPV_DIR})
set(BENDRAY_SPV_HEADERS "")
# The timed variants (-DBR_CLOCK, VK_KHR_shader_clock) serve `bendray profile --backend vulkan`.
foreach(variant "render_fp32;render.comp;kRenderFp32Spv;-DBR_FP32"
                "render_fp64;render.comp;kRenderFp64Spv;"
                "render_fp32_clock;render.comp;kRenderFp32ClockSpv;-DBR_FP32,-DBR_CLOCK"
                "render_fp64_clock;render.comp;kRenderFp64ClockSpv;-DBR_CLOCK"
                "probe_fp64;probe.comp;kProbeFp64Spv;"
                "display;display.comp;kDisplaySpv;")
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
add_dependencies(bendray_vulkan bendray_kernels)
target_include_directories(bendray_vulkan PRIVATE ${BENDRAY_SPV_DIR})
# --- end of the Vulkan backend ------------------------------------------------------------

# --- the optional scene-loader fuzzer (docs/stability.md) --------------------------------
option(BENDRAY_BUILD_FUZZERS "Build the libFuzzer targets (clang only; see tools/fuzz.sh)" OFF)
if(CMAKE_CXX_COMPILER_ID MATCHES "Clang" AND BENDRAY_BUILD_FUZZERS)
  # The loader's sources only, with toml++ compiled in header-only so the parser is
  # instrumented too (tools/fuzz.sh builds the same target without CMake).
  file(GLOB _fuzzscene CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/scene/*.cpp ${CMAKE_SOURCE_DIR}/src/loader/*.cpp)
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

include(cmake/install.cmake)
