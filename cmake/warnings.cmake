# Warnings and sanitizers of gim's own targets. Not add_compile_options / add_link_options: those
# are directory-wide, so they would also reach whatever a parent project builds beside gim. Here
# they are usage requirements of one INTERFACE target, gim_warnings, which every compiled target
# defined under this source tree (engine modules, tools, tests, benchmarks, fuzzers) links
# PRIVATE through $<BUILD_INTERFACE:...>, so the installed package never names it. The link is
# made by a sweep deferred to the end of the top-level CMakeLists: targets added anywhere, later,
# get it without a line of their own. Included by the top-level CMakeLists.
add_library(gim_warnings INTERFACE)
target_compile_options(gim_warnings INTERFACE -Wall -Wextra)
if(GIM_SANITIZE)
  target_compile_options(gim_warnings INTERFACE -fsanitize=address,undefined -fno-omit-frame-pointer
                                                -fno-sanitize-recover=undefined)
  target_link_options(gim_warnings INTERFACE -fsanitize=address,undefined)
endif()

# Links gim_warnings to every library and executable built in `dir` and its subdirectories.
function(gim_link_warnings dir)
  get_property(targets DIRECTORY ${dir} PROPERTY BUILDSYSTEM_TARGETS)
  foreach(t IN LISTS targets)
    get_target_property(type ${t} TYPE)
    if(type MATCHES "^(STATIC_LIBRARY|SHARED_LIBRARY|MODULE_LIBRARY|OBJECT_LIBRARY|EXECUTABLE)$")
      target_link_libraries(${t} PRIVATE $<BUILD_INTERFACE:gim_warnings>)
    endif()
  endforeach()
  get_property(subdirs DIRECTORY ${dir} PROPERTY SUBDIRECTORIES)
  foreach(sub IN LISTS subdirs)
    gim_link_warnings(${sub})
  endforeach()
endfunction()
cmake_language(DEFER CALL gim_link_warnings ${CMAKE_CURRENT_SOURCE_DIR})
