# One doctest executable per module: tests/test_<module>.cpp links gim_<module> (and what it needs).
add_library(gim_test_main STATIC test_main.cpp)
target_link_libraries(gim_test_main PUBLIC doctest::doctest)
target_include_directories(gim_test_main PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})

function(gim_test name)
  cmake_parse_arguments(T "" "" "DEPS" ${ARGN})
  if(NOT EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/test_${name}.cpp)
    message(FATAL_ERROR "gim_test(${name}): tests/test_${name}.cpp is missing")
  endif()
  add_executable(test_${name} test_${name}.cpp)
  target_link_libraries(test_${name} PRIVATE gim_test_main ${T_DEPS})
  target_compile_definitions(test_${name} PRIVATE GIM_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                                  GIM_BINARY_DIR="${PROJECT_BINARY_DIR}")
  # A test case whose doctest::skip holds runs nothing: ctest reports it as skipped, not passed.
  doctest_discover_tests(test_${name} TEST_PREFIX "${name}: "
                         PROPERTIES SKIP_REGULAR_EXPRESSION "test cases: +0 [|]")
endfunction()

gim_test(mesh     DEPS gim_mesh)
gim_test(io       DEPS gim_io gim_features)
gim_test(features DEPS gim_features)
gim_test(param    DEPS gim_param gim_scenes)
gim_test(scenes   DEPS gim_scenes gim_features)
gim_test(cut      DEPS gim_cut gim_scenes gim_features)
gim_test(snap     DEPS gim_snap gim_scenes)
gim_test(seam     DEPS gim_seam gim_bake gim_scenes gim_eval gim_remesh)
gim_test(charts   DEPS gim_charts gim_bake gim_scenes gim_eval gim_remesh gim_io gim_repair)
gim_test(sample   DEPS gim_sample gim_remesh gim_scenes)
gim_test(format   DEPS gim_format gim_scenes)
gim_test(remesh   DEPS gim_remesh gim_sample gim_eval gim_scenes)
gim_test(eval     DEPS gim_eval gim_scenes gim_io)
gim_test(pipeline DEPS gim_engine)
gim_test(io_scene DEPS gim_io)
gim_test(scenebake DEPS gim_scenebake gim_sceneeval gim_scenes gim_io gim_eval gim_export)
gim_test(repair   DEPS gim_repair gim_scenes CGAL::CGAL)
gim_test(attrib   DEPS gim_attrib gim_sample gim_snap gim_features gim_scenes)
gim_test(export   DEPS gim_export gim_scenes gim_bake gim_remesh)
gim_test(lod      DEPS gim_lod gim_bake gim_eval gim_remesh gim_scenes)
gim_test(packing  DEPS gim_gimage)
# The Khronos glTF validator (tools/install-gltf-validator.sh) on a scene written by test_export;
# skipped (77) when Node.js or the validator is not installed.
if(TARGET test_export)
  add_test(NAME "export: write the validator's scene"
           COMMAND test_export "--test-case=writes the scene for the glTF validator into the build folder")
  set_tests_properties("export: write the validator's scene" PROPERTIES FIXTURES_SETUP gim_export_glb)
  find_program(GIM_NODE node)
  if(GIM_NODE)
    add_test(NAME "export: glTF validator"
             COMMAND ${GIM_NODE} ${PROJECT_SOURCE_DIR}/tools/gltf-validate.mjs
                     ${PROJECT_BINARY_DIR}/export/validator_scene.glb ${PROJECT_BINARY_DIR}/export/validator_large.glb)
  else()
    add_test(NAME "export: glTF validator" COMMAND sh -c "echo 'node not found: skipped'; exit 77")
  endif()
  set_tests_properties("export: glTF validator" PROPERTIES FIXTURES_REQUIRED gim_export_glb SKIP_RETURN_CODE 77)
endif()
if(TARGET gim_vk)
  gim_test(vk DEPS gim_vk gim_engine)
endif()

# The command-line program: errors, exit codes, no partial output.
if(NOT EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.sh)
  message(FATAL_ERROR "tests/cli_test.sh is missing")
endif()
if(TRUE)
  add_test(NAME "cli: end to end" COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/cli_test.sh $<TARGET_FILE:gim> ${PROJECT_SOURCE_DIR})
endif()
# gltfpack's EXT_meshopt_compression (tools/install-gltfpack.sh) on the bundled scenes; skipped
# (77) when Node.js or gltfpack is not installed.
if(NOT EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/gltfpack_test.sh)
  message(FATAL_ERROR "tests/gltfpack_test.sh is missing")
endif()
add_test(NAME "io: gltfpack -c / -cc scenes read as the uncompressed ones"
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/gltfpack_test.sh $<TARGET_FILE:gim> ${PROJECT_SOURCE_DIR})
set_tests_properties("io: gltfpack -c / -cc scenes read as the uncompressed ones" PROPERTIES SKIP_RETURN_CODE 77)
