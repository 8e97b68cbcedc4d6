# The Vulkan renderer: gim_vk (engine/vk/*.cpp + SPIR-V compiled from shaders/ at build time and
# embedded as uint32 arrays) and the benchmark gim_render_bench. Included by the top-level
# CMakeLists when GIM_BUILD_VULKAN is ON.
find_package(Vulkan REQUIRED)
find_program(GLSLANG_VALIDATOR glslangValidator)
if(NOT GLSLANG_VALIDATOR)
  message(FATAL_ERROR "GIM_BUILD_VULKAN=ON needs glslangValidator (package glslang-tools) to compile shaders/; "
                      "install it or configure with -DGIM_BUILD_VULKAN=OFF")
endif()

set(gim_root ${CMAKE_CURRENT_LIST_DIR}/..)
set(gim_spv_dir ${CMAKE_BINARY_DIR}/generated/spirv)
file(GLOB gim_shaders CONFIGURE_DEPENDS ${gim_root}/shaders/*.comp ${gim_root}/shaders/*.vert ${gim_root}/shaders/*.frag)
file(GLOB gim_shader_includes CONFIGURE_DEPENDS ${gim_root}/shaders/*.glsl ${gim_root}/shaders/*.h)

# One header per shader: `const uint32_t gim_spv_<name>_<stage>[] = {...};` written by glslangValidator.
set(gim_spv_headers)
foreach(shader ${gim_shaders})
  get_filename_component(name ${shader} NAME_WE)
  get_filename_component(ext ${shader} LAST_EXT)
  string(SUBSTRING ${ext} 1 -1 stage)
  set(var gim_spv_${name}_${stage})
  set(out ${gim_spv_dir}/${name}_${stage}.spv.h)
  add_custom_command(
    OUTPUT ${out}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${gim_spv_dir}
    COMMAND ${GLSLANG_VALIDATOR} -V --target-env vulkan1.1 --quiet -I${gim_root}/shaders --vn ${var} -o ${out} ${shader}
    DEPENDS ${shader} ${gim_shader_includes}
    COMMENT "glslangValidator ${name}.${stage}"
    VERBATIM)
  list(APPEND gim_spv_headers ${out})
endforeach()

file(GLOB gim_vk_srcs CONFIGURE_DEPENDS ${gim_root}/engine/vk/*.cpp)
add_library(gim_vk STATIC ${gim_vk_srcs} ${gim_spv_headers})
# Build-tree include paths only: installed, gim_core's include/ and include/gim serve (cmake/package.cmake
# installs and exports gim_vk in the gim::render set).
target_include_directories(gim_vk PUBLIC $<BUILD_INTERFACE:${gim_root}/engine> $<BUILD_INTERFACE:${gim_root}/shaders>
                                  PRIVATE ${gim_spv_dir})
target_link_libraries(gim_vk PUBLIC gim_gimage gim_remesh gim_lod Vulkan::Vulkan PRIVATE OpenImageIO::OpenImageIO)

file(GLOB gim_render_bench_srcs CONFIGURE_DEPENDS ${gim_root}/bench/render/*.cpp)
if(gim_render_bench_srcs)
  add_executable(gim_render_bench ${gim_render_bench_srcs})
  target_link_libraries(gim_render_bench PRIVATE gim_vk gim_engine)
endif()
