# libFuzzer harnesses (GIM_FUZZ=ON, clang only): one executable per reader, the engine
# libraries they reach instrumented for coverage, everything under AddressSanitizer and
# UndefinedBehaviorSanitizer. tests/fuzz/run.sh configures, builds and runs them.
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "GIM_FUZZ=ON needs clang for libFuzzer (this build uses ${CMAKE_CXX_COMPILER_ID} "
                      "${CMAKE_CXX_COMPILER}): configure a separate build folder with -DCMAKE_CXX_COMPILER=clang++, "
                      "or run tests/fuzz/run.sh BUILD_DIR")
endif()

set(GIM_FUZZ_SANITIZERS -fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer -g)
# Only the libraries the harnesses link: coverage for the fuzzer, sanitizers for the findings.
foreach(lib gim_mesh gim_gimage gim_io gim_features gim_format)
  target_compile_options(${lib} PRIVATE -fsanitize=fuzzer-no-link ${GIM_FUZZ_SANITIZERS})
endforeach()

function(gim_fuzzer name source)
  add_executable(${name} ${source})
  target_compile_options(${name} PRIVATE -fsanitize=fuzzer ${GIM_FUZZ_SANITIZERS})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_libraries(${name} PRIVATE ${ARGN})
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
endfunction()

set(GIM_FUZZERS)
foreach(ext obj off ply gltf glb)
  gim_fuzzer(fuzz_${ext} fuzz_mesh.cpp gim_io)
  target_compile_definitions(fuzz_${ext} PRIVATE GIM_FUZZ_EXT=".${ext}")
  list(APPEND GIM_FUZZERS fuzz_${ext})
endforeach()
gim_fuzzer(fuzz_gimexr fuzz_gimexr.cpp gim_format)
gim_fuzzer(fuzz_edges fuzz_edges.cpp gim_features)
list(APPEND GIM_FUZZERS fuzz_gimexr fuzz_edges)

# The seed writer: gim's own writers, sanitized but not a fuzzer.
add_executable(fuzz_seeds fuzz_seeds.cpp)
target_compile_options(fuzz_seeds PRIVATE ${GIM_FUZZ_SANITIZERS})
target_link_options(fuzz_seeds PRIVATE -fsanitize=address,undefined)
target_link_libraries(fuzz_seeds PRIVATE gim_io gim_format)

add_custom_target(gim_fuzzers DEPENDS ${GIM_FUZZERS} fuzz_seeds)
