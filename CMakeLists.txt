cmake_minimum_required(VERSION 3.25)
project(gim VERSION 0.2.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(PROJECT_IS_TOP_LEVEL AND NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(GIM_SANITIZE "Build with -fsanitize=address,undefined" OFF)
option(GIM_BUILD_TESTS "Build the unit tests" ON)
option(GIM_BUILD_VULKAN "Build the Vulkan renderer" ON)

# -Wall -Wextra and GIM_SANITIZE's flags: usage requirements of the INTERFACE target gim_warnings,
# linked by every compiled target of this tree (not add_compile_options: nothing leaks into a
# parent project or the installed package).
include(cmake/warnings.cmake)

find_package(glm REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(TinyGLTF REQUIRED)
find_package(OpenImageIO REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(meshoptimizer REQUIRED)  # EXT_meshopt_compression in the glTF reader; the benchmark's peer
# Debian 12's OpenImageIO config names /usr/include/opencv4 even when OpenCV is not installed:
# drop include directories that do not exist.
get_target_property(_oiio_inc OpenImageIO::OpenImageIO INTERFACE_INCLUDE_DIRECTORIES)
if(_oiio_inc)
  set(_oiio_keep)
  foreach(_d IN LISTS _oiio_inc)
    if(EXISTS "${_d}" OR _d MATCHES "^\\$<")
      list(APPEND _oiio_keep "${_d}")
    endif()
  endforeach()
  set_target_properties(OpenImageIO::OpenImageIO PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${_oiio_keep}")
endif()
find_package(Threads REQUIRED)

# One static library per engine module (engine/<module>/*.cpp). Data flows one way:
# core -> mesh -> io, features -> param -> snap -> sample -> format -> remesh -> eval -> vk.
function(gim_module name)
  cmake_parse_arguments(M "" "" "DEPS" ${ARGN})
  file(GLOB srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/engine/${name}/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/engine/${name}/*.h)
  add_library(gim_${name} STATIC ${srcs})
  target_include_directories(gim_${name} PUBLIC $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/engine> $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/shaders>)
  target_link_libraries(gim_${name} PUBLIC gim_core ${M_DEPS})
endfunction()

# gim_core: headers of engine/ ("io/io.h"), shaders/ ("gim_conventions.h") and include/ (<gim/gim.h>);
# installed, include/ and include/gim (cmake/package.cmake).
add_library(gim_core INTERFACE)
target_include_directories(gim_core INTERFACE
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/engine> $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/shaders>
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/include>
  $<INSTALL_INTERFACE:include> $<INSTALL_INTERFACE:include/gim>)
target_compile_features(gim_core INTERFACE cxx_std_20)
target_link_libraries(gim_core INTERFACE glm::glm)

gim_module(gimage   DEPS gim_core)   # leaf: GeometryImage, RenderMesh, Scene (GLM only)
gim_module(mesh     DEPS gim_core)
gim_module(io       DEPS gim_mesh gim_gimage TinyGLTF::TinyGLTF nlohmann_json::nlohmann_json meshoptimizer::meshoptimizer)
gim_module(features DEPS gim_mesh)
gim_module(scenes   DEPS gim_mesh)   # meshes generated in code (tests, default scene, benchmark)
gim_module(param    DEPS gim_mesh Eigen3::Eigen)
target_link_libraries(gim_param PRIVATE Threads::Threads)   # u and v solved side by side
# CHOLMOD (SuiteSparse) factors the parameterization's preconditioner several times faster than
# Eigen's simplicial Cholesky; without it the param module falls back to Eigen's own solver.
option(GIM_USE_CHOLMOD "Use SuiteSparse CHOLMOD in the parameterization when found" ON)
if(GIM_USE_CHOLMOD)
  find_path(CHOLMOD_INCLUDE_DIR cholmod.h PATH_SUFFIXES suitesparse)
  find_library(CHOLMOD_LIBRARY cholmod)
  find_library(SUITESPARSECONFIG_LIBRARY suitesparseconfig)
  if(CHOLMOD_INCLUDE_DIR AND CHOLMOD_LIBRARY AND SUITESPARSECONFIG_LIBRARY)
    message(STATUS "CHOLMOD: ${CHOLMOD_LIBRARY}")
    target_include_directories(gim_param PRIVATE ${CHOLMOD_INCLUDE_DIR})
    # Installed, gim::cholmod: the package config finds the same two libraries (gimConfig.cmake).
    target_link_libraries(gim_param PRIVATE $<BUILD_INTERFACE:${CHOLMOD_LIBRARY}> $<BUILD_INTERFACE:${SUITESPARSECONFIG_LIBRARY}>
                                            $<INSTALL_INTERFACE:gim::cholmod>)
    set(GIM_HAVE_CHOLMOD ON)
    target_compile_definitions(gim_param PRIVATE GIM_HAVE_CHOLMOD=1)
  else()
    message(STATUS "CHOLMOD not found (libsuitesparse-dev): the parameterization uses Eigen's Cholesky")
  endif()
endif()
gim_module(cut      DEPS gim_features)
gim_module(snap     DEPS gim_features gim_param)
gim_module(seam     DEPS gim_cut gim_param gim_snap)   # seamless square boundary of a cut mesh
gim_module(charts   DEPS gim_seam gim_features Eigen3::Eigen)   # multi-chart segmentation and border spacings
gim_module(sample   DEPS gim_snap gim_gimage)
gim_module(format   DEPS gim_gimage OpenImageIO::OpenImageIO nlohmann_json::nlohmann_json)
gim_module(remesh   DEPS gim_gimage)
gim_module(lod      DEPS gim_gimage)     # level-of-detail selection and crack-free stream (CPU reference)
gim_module(eval     DEPS gim_features gim_io gim_remesh gim_lod)
gim_module(bake     DEPS gim_sample gim_param gim_features gim_cut gim_seam gim_charts gim_remesh gim_eval gim_lod)
# Scenes (issue: glTF scenes). Each line is enabled by whoever creates its folder.
gim_module(repair   DEPS gim_mesh)                       # polygon-soup repair, components
# CGAL 5.5 (header-only): the oracle of tests/test_repair.cpp (engine/repair/repair.h says why
# the module itself does not use it).
if(GIM_BUILD_TESTS)
  find_package(CGAL REQUIRED)
endif()
gim_module(attrib   DEPS gim_param gim_snap gim_eval gim_gimage Threads::Threads) # base-colour attribute images
gim_module(export   DEPS gim_remesh gim_io OpenImageIO::OpenImageIO nlohmann_json::nlohmann_json)  # scene -> glTF 2.0
gim_module(scenebake DEPS gim_bake gim_repair gim_attrib gim_io gim_eval gim_remesh)      # input scene -> Scene
gim_module(sceneeval DEPS gim_attrib gim_eval gim_remesh gim_io)     # colour fidelity of scenes

add_library(gim_engine INTERFACE)
target_link_libraries(gim_engine INTERFACE gim_gimage gim_scenes gim_io gim_features gim_param gim_snap gim_sample gim_format gim_remesh gim_lod gim_eval gim_cut gim_seam gim_charts gim_bake gim_export gim_repair gim_attrib gim_scenebake gim_sceneeval)

if(GIM_BUILD_VULKAN AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/cmake/vulkan.cmake)
  include(cmake/vulkan.cmake)   # defines gim_vk (renderer + embedded SPIR-V)
endif()

add_executable(gim tools/gim.cpp)
file(GLOB gim_tool_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tools/cli/*.cpp)
if(NOT TARGET gim_vk)
  list(FILTER gim_tool_srcs EXCLUDE REGEX "/render\\.cpp$")
endif()
target_sources(gim PRIVATE ${gim_tool_srcs})
target_include_directories(gim PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/tools)
target_link_libraries(gim PRIVATE gim_engine)
if(TARGET gim_vk)
  target_link_libraries(gim PRIVATE gim_vk)
  target_compile_definitions(gim PRIVATE GIM_HAVE_VULKAN=1)
endif()

file(GLOB bench_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench/*.cpp)
if(bench_srcs)
  add_executable(gim_bench ${bench_srcs})
  target_link_libraries(gim_bench PRIVATE gim_engine meshoptimizer::meshoptimizer)
  target_compile_definitions(gim_bench PRIVATE GIM_SOURCE_DIR="${PROJECT_SOURCE_DIR}" GIM_HAVE_MESHOPT=1)
endif()

# gim_lod_bench: GPU level of detail against the full image and a meshoptimizer LOD chain.
if(TARGET gim_vk)
  add_executable(gim_lod_bench bench/lod/lod_bench.cpp)
  target_link_libraries(gim_lod_bench PRIVATE gim_vk gim_engine meshoptimizer::meshoptimizer)
  target_compile_definitions(gim_lod_bench PRIVATE GIM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()

if(GIM_BUILD_TESTS)
  enable_testing()
  find_package(doctest REQUIRED)
  include(doctest)
  add_subdirectory(tests)
endif()

# libFuzzer harnesses (clang only): tests/fuzz/run.sh BUILD_DIR configures, builds and runs them.
option(GIM_FUZZ "Build the libFuzzer harnesses of tests/fuzz (needs clang)" OFF)
if(GIM_FUZZ)
  add_subdirectory(tests/fuzz)
endif()

# Install rules, the CMake package gim (gim::gim, gim::render, gim::bake), gim.pc and CPack (DEB).
include(cmake/package.cmake)
