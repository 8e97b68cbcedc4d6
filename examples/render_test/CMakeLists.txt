# Headless render tests of another project, built against an installed gim only:
#   cmake -S examples/render_test -B /tmp/rt-build -DCMAKE_PREFIX_PATH=/tmp/gim-prefix
#   cmake --build /tmp/rt-build && ctest --test-dir /tmp/rt-build --output-on-failure
# GIM_UPDATE_GOLDEN=1 ctest ... rewrites golden/*.png (and fails; rerun without it).
cmake_minimum_required(VERSION 3.25)
project(gim_render_test LANGUAGES CXX)

find_package(gim 0.2 CONFIG REQUIRED)
enable_testing()

# gim::render alone: a geometry image made in code.
add_executable(tent tent.cpp)
target_link_libraries(tent PRIVATE gim::render)
# gim::gim: read, bake, render.
add_executable(bake_cube bake_cube.cpp)
target_link_libraries(bake_cube PRIVATE gim::gim)
foreach(t tent bake_cube)
  target_compile_options(${t} PRIVATE -Wall -Wextra)
endforeach()

add_test(NAME tent COMMAND tent ${CMAKE_CURRENT_SOURCE_DIR}/golden)
add_test(NAME bake_cube COMMAND bake_cube ${CMAKE_CURRENT_SOURCE_DIR}/cube.obj ${CMAKE_CURRENT_SOURCE_DIR}/golden)

# find_package(gim COMPONENTS render) needs nothing but GLM, Vulkan and OpenImageIO: configure
# and build render_only/ (the tent program again) with Eigen, TinyGLTF, nlohmann_json,
# meshoptimizer and Threads hidden.
add_test(NAME render_component_alone
         COMMAND sh -c "\"$0\" -S \"$1\" -B \"$2\" -Dgim_DIR=\"$3\" -DCMAKE_DISABLE_FIND_PACKAGE_Eigen3=ON -DCMAKE_DISABLE_FIND_PACKAGE_TinyGLTF=ON -DCMAKE_DISABLE_FIND_PACKAGE_nlohmann_json=ON -DCMAKE_DISABLE_FIND_PACKAGE_meshoptimizer=ON -DCMAKE_DISABLE_FIND_PACKAGE_Threads=ON && \"$0\" --build \"$2\""
                 ${CMAKE_COMMAND} ${CMAKE_CURRENT_SOURCE_DIR}/render_only ${CMAKE_CURRENT_BINARY_DIR}/render_only ${gim_DIR})
