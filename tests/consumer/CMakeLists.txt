# A project that uses an installed quadsmc, as a user's own code would:
#   cmake -S tests/consumer -B build-consumer -DCMAKE_PREFIX_PATH=<prefix> && cmake --build build-consumer
cmake_minimum_required(VERSION 3.25)
project(quadsmc_consumer LANGUAGES CXX)

find_package(quadsmc 0.1 REQUIRED)

add_executable(helix_check helix_check.cc)
# quadsmc::io brings the built-in scenarios (and quadsmc::core through it); C++20 comes with the targets.
target_link_libraries(helix_check PRIVATE quadsmc::core quadsmc::io)
