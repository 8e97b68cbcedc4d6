# gim as a library for other projects. Included at the end of the top-level CMakeLists.
#
#   cmake --install BUILD --prefix P     P/bin/gim, P/lib/libgim_*.a, P/include/gim/...,
#                                        P/lib/cmake/gim/gimConfig.cmake (+ version, targets),
#                                        P/lib/pkgconfig/gim.pc
#   cd BUILD && cpack -G DEB              gim_<version>_<arch>.deb (installs into /usr)
#
# Targets (in this build as ALIAS, installed in namespace gim::):
#   gim::render  the renderer (gim_vk) and what it needs: GeometryImage / RenderMesh / Scene
#                (gim_gimage), the CPU reconstruction (gim_remesh), the LOD reference (gim_lod:
#                selection and crack-free stream, for LOD draws), PNG through vk::readPng and
#                vk::writePng. GLM, Vulkan and OpenImageIO only (find_package(gim COMPONENTS render)
#                needs nothing else on the consumer's machine).
#   gim::bake    meshes and scenes to geometry images: readers (io), repair, the baking stages,
#                scene baking and the .gim.exr format (adds Eigen, TinyGLTF, nlohmann_json,
#                meshoptimizer, Threads, CHOLMOD when gim was built with it).
#   gim::gim     everything (every engine module and the renderer).
#   gim::cli     the gim program (imported executable).
#   gim::gim_<module>  each engine module on its own.
# Headers: P/include/gim/<module>/*.h (engine/<module>), P/include/gim/*.h (shaders/*.h, the
# umbrella headers gim.h, gim_render.h, gim_bake.h and the generated gim_config.h). Both
# P/include and P/include/gim are on the targets' include path: <gim/gim.h> and the engine's
# own "io/io.h" style resolve.
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)

option(GIM_INSTALL "Generate gim's install rules and CPack package" ${PROJECT_IS_TOP_LEVEL})
set(GIM_CMAKE_INSTALL_DIR ${CMAKE_INSTALL_LIBDIR}/cmake/gim)

# ---- targets ------------------------------------------------------------------------------------

# Strips the link-item generator expressions CMake writes into LINK_LIBRARIES: build-only items
# vanish, $<LINK_ONLY:x> and $<INSTALL_INTERFACE:x> become x.
function(_gim_link_item item out)
  if(item MATCHES "^\\$<BUILD_INTERFACE:")
    set(item "")
  endif()
  string(REGEX REPLACE "^\\$<(LINK_ONLY|INSTALL_INTERFACE):(.*)>$" "\\2" item "${item}")
  set(${out} "${item}" PARENT_SCOPE)
endfunction()

# Depth-first over gim_* link dependencies of `target`; appends post-order (dependencies first)
# to the global property GIM_PKG_ORDER, other items (Vulkan::Vulkan, paths) to GIM_PKG_EXTERNAL.
function(_gim_visit target)
  get_property(seen GLOBAL PROPERTY GIM_PKG_ORDER)
  if(target IN_LIST seen)
    return()
  endif()
  get_target_property(type ${target} TYPE)
  if(type STREQUAL "INTERFACE_LIBRARY")
    get_target_property(deps ${target} INTERFACE_LINK_LIBRARIES)
  else()
    get_target_property(deps ${target} LINK_LIBRARIES)
  endif()
  foreach(dep IN LISTS deps)
    _gim_link_item("${dep}" dep)
    if(dep STREQUAL "" OR dep MATCHES "-NOTFOUND$")
      continue()
    elseif(TARGET ${dep} AND dep MATCHES "^gim_")
      _gim_visit(${dep})
    else()
      set_property(GLOBAL APPEND PROPERTY GIM_PKG_EXTERNAL "${dep}")
    endif()
  endforeach()
  set_property(GLOBAL APPEND PROPERTY GIM_PKG_ORDER ${target})
endfunction()

# The gim_* targets `out_var` reaches from the targets after it (them included), dependencies
# first, and the external items they link in `out_var`_EXTERNAL.
function(_gim_closure out_var)
  set_property(GLOBAL PROPERTY GIM_PKG_ORDER "")
  set_property(GLOBAL PROPERTY GIM_PKG_EXTERNAL "")
  foreach(t IN LISTS ARGN)
    _gim_visit(${t})
  endforeach()
  get_property(order GLOBAL PROPERTY GIM_PKG_ORDER)
  get_property(external GLOBAL PROPERTY GIM_PKG_EXTERNAL)
  list(REMOVE_DUPLICATES external)
  set(${out_var} ${order} PARENT_SCOPE)
  set(${out_var}_EXTERNAL ${external} PARENT_SCOPE)
endfunction()

add_library(gim_lib_bake INTERFACE)
target_link_libraries(gim_lib_bake INTERFACE gim_io gim_repair gim_bake gim_scenebake gim_format gim_scenes)
set_target_properties(gim_lib_bake PROPERTIES EXPORT_NAME bake)
add_library(gim::bake ALIAS gim_lib_bake)

add_library(gim_lib INTERFACE)
target_link_libraries(gim_lib INTERFACE gim_engine gim_lib_bake)
set_target_properties(gim_lib PROPERTIES EXPORT_NAME gim)
add_library(gim::gim ALIAS gim_lib)

set(_gim_render_roots gim_core gim_gimage gim_remesh gim_lod)
if(TARGET gim_vk)
  add_library(gim_lib_render INTERFACE)
  target_link_libraries(gim_lib_render INTERFACE gim_vk gim_gimage gim_remesh gim_lod)
  set_target_properties(gim_lib_render PROPERTIES EXPORT_NAME render)
  add_library(gim::render ALIAS gim_lib_render)
  target_link_libraries(gim_lib INTERFACE gim_lib_render)
  list(APPEND _gim_render_roots gim_lib_render)
  set(GIM_HAVE_VULKAN 1)
else()
  set(GIM_HAVE_VULKAN 0)
endif()
if(GIM_HAVE_CHOLMOD)
  set(GIM_HAVE_CHOLMOD 1)
else()
  set(GIM_HAVE_CHOLMOD 0)
endif()
set_target_properties(gim PROPERTIES EXPORT_NAME cli)
add_executable(gim::cli ALIAS gim)

# The render set (its own export file, loaded alone by COMPONENTS render) and the rest.
_gim_closure(GIM_RENDER_TARGETS ${_gim_render_roots})
set(_gim_render_allowed glm::glm Vulkan::Vulkan OpenImageIO::OpenImageIO)
foreach(dep IN LISTS GIM_RENDER_TARGETS_EXTERNAL)
  if(NOT dep IN_LIST _gim_render_allowed)
    message(WARNING "gim::render links ${dep}: the render component promises GLM, Vulkan and OpenImageIO "
                    "only (cmake/package.cmake, gimConfig.cmake.in); keep ${dep} out of gim_vk's dependencies "
                    "or add it to the render component's find_dependency calls")
  endif()
endforeach()
_gim_closure(GIM_ALL_TARGETS gim_lib)
set(GIM_REST_TARGETS ${GIM_ALL_TARGETS})
list(REMOVE_ITEM GIM_REST_TARGETS ${GIM_RENDER_TARGETS})

# The umbrella headers' configuration: version and what this build has.
configure_file(${CMAKE_CURRENT_LIST_DIR}/gim_config.h.in ${PROJECT_BINARY_DIR}/include/gim/gim_config.h @ONLY)

if(NOT GIM_INSTALL)
  return()
endif()

# ---- install ------------------------------------------------------------------------------------

install(TARGETS ${GIM_RENDER_TARGETS} EXPORT gimRenderTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(TARGETS ${GIM_REST_TARGETS} EXPORT gimTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(TARGETS gim EXPORT gimTargets RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(EXPORT gimRenderTargets NAMESPACE gim:: DESTINATION ${GIM_CMAKE_INSTALL_DIR})
install(EXPORT gimTargets NAMESPACE gim:: DESTINATION ${GIM_CMAKE_INSTALL_DIR})

set(_gim_header_excludes)
if(NOT TARGET gim_vk)
  set(_gim_header_excludes PATTERN "vk" EXCLUDE)
endif()
install(DIRECTORY ${PROJECT_SOURCE_DIR}/engine/ DESTINATION include/gim
        FILES_MATCHING PATTERN "*.h" ${_gim_header_excludes})
file(GLOB _gim_shader_headers ${PROJECT_SOURCE_DIR}/shaders/*.h)
install(FILES ${_gim_shader_headers} ${PROJECT_BINARY_DIR}/include/gim/gim_config.h DESTINATION include/gim)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/include/gim/ DESTINATION include/gim FILES_MATCHING PATTERN "*.h")

configure_package_config_file(${CMAKE_CURRENT_LIST_DIR}/gimConfig.cmake.in ${PROJECT_BINARY_DIR}/gimConfig.cmake
                              INSTALL_DESTINATION ${GIM_CMAKE_INSTALL_DIR})
write_basic_package_version_file(${PROJECT_BINARY_DIR}/gimConfigVersion.cmake COMPATIBILITY SameMinorVersion)
install(FILES ${PROJECT_BINARY_DIR}/gimConfig.cmake ${PROJECT_BINARY_DIR}/gimConfigVersion.cmake
        DESTINATION ${GIM_CMAKE_INSTALL_DIR})

# pkg-config: every static library, dependents first; relocatable (prefix from the file's place).
set(GIM_PC_LIBS)
set(_gim_reversed ${GIM_ALL_TARGETS})
list(REVERSE _gim_reversed)
foreach(t IN LISTS _gim_reversed)
  get_target_property(type ${t} TYPE)
  if(type STREQUAL "STATIC_LIBRARY")
    string(APPEND GIM_PC_LIBS " -l${t}")
  endif()
endforeach()
set(GIM_PC_REQUIRES "glm eigen3 tinygltf OpenImageIO nlohmann_json")
if(TARGET gim_vk)
  string(APPEND GIM_PC_REQUIRES " vulkan")
endif()
# meshoptimizer ships no pkg-config file.
set(GIM_PC_EXTRA_LIBS " -lmeshoptimizer")
if(GIM_HAVE_CHOLMOD)
  string(APPEND GIM_PC_EXTRA_LIBS " -lcholmod -lsuitesparseconfig")
endif()
file(RELATIVE_PATH GIM_PC_PREFIX_FROM_PCFILEDIR "/p/${CMAKE_INSTALL_LIBDIR}/pkgconfig" "/p")
configure_file(${CMAKE_CURRENT_LIST_DIR}/gim.pc.in ${PROJECT_BINARY_DIR}/gim.pc @ONLY)
install(FILES ${PROJECT_BINARY_DIR}/gim.pc DESTINATION ${CMAKE_INSTALL_LIBDIR}/pkgconfig)

# ---- Debian package -----------------------------------------------------------------------------

set(CPACK_PACKAGE_NAME gim)
set(CPACK_PACKAGE_VENDOR "gim")
set(CPACK_PACKAGE_CONTACT "gim developers <gim@localhost>" CACHE STRING "Maintainer of the Debian package")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY
    "geometry images that keep sharp edges: baker, headless Vulkan renderer, C++20 static libraries")
set(CPACK_PACKAGE_VERSION ${PROJECT_VERSION})
set(CPACK_GENERATOR DEB)
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION libdevel)
# Static libraries: a consumer links gim's dependencies itself, so their -dev packages (which
# pull in the shared libraries); lavapipe for headless rendering without a GPU. The gim
# program's own shared libraries come from dpkg-shlibdeps.
set(_gim_deb_depends libglm-dev "libeigen3-dev (>= 3.4)" libtinygltf-dev libopenimageio-dev nlohmann-json3-dev
                     libmeshoptimizer-dev)
if(TARGET gim_vk)
  list(APPEND _gim_deb_depends libvulkan-dev mesa-vulkan-drivers)
  set(CPACK_DEBIAN_PACKAGE_RECOMMENDS "vulkan-validationlayers")
endif()
if(GIM_HAVE_CHOLMOD)
  list(APPEND _gim_deb_depends libsuitesparse-dev)
endif()
find_program(GIM_DPKG_SHLIBDEPS dpkg-shlibdeps)
if(GIM_DPKG_SHLIBDEPS)
  set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
else()
  list(APPEND _gim_deb_depends libopenimageio2.4 libtinygltf2d)
  if(TARGET gim_vk)
    list(APPEND _gim_deb_depends libvulkan1)
  endif()
endif()
list(JOIN _gim_deb_depends ", " CPACK_DEBIAN_PACKAGE_DEPENDS)
include(CPack)
