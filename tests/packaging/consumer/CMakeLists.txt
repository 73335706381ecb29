# A program outside the Quell tree that uses the installed package, as a user's project would.
cmake_minimum_required(VERSION 3.25)
project(quell_consumer LANGUAGES CXX)
find_package(quell 0.1 REQUIRED)
add_executable(quell_consumer main.cpp)
target_link_libraries(quell_consumer PRIVATE quell::core)
