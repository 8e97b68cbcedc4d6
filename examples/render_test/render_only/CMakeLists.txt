# The tent render test linked with gim::render only, from find_package(gim COMPONENTS render):
# configured and built by the parent's render_component_alone test with Eigen, TinyGLTF,
# nlohmann_json, meshoptimizer and Threads hidden, so it proves the render component does not need them.
cmake_minimum_required(VERSION 3.25)
project(gim_render_only LANGUAGES CXX)
find_package(gim 0.2 CONFIG REQUIRED COMPONENTS render)
if(TARGET gim::gim_param OR TARGET Eigen3::Eigen OR TARGET TinyGLTF::TinyGLTF)
  message(FATAL_ERROR "find_package(gim COMPONENTS render) loaded more than the renderer's targets")
endif()
add_executable(tent ../tent.cpp)
target_include_directories(tent PRIVATE ..)
target_link_libraries(tent PRIVATE gim::render)
target_compile_options(tent PRIVATE -Wall -Wextra)
