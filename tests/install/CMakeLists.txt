# SPDX-License-Identifier: Apache-2.0
# A tiny consumer of an installed meshpost (draco's install test): configured and
# built by tests/install/check.cmake against `cmake --install` into a temp prefix.
cmake_minimum_required(VERSION 3.22)
project(meshpost_consumer LANGUAGES CXX)
find_package(meshpost 0.1 REQUIRED)
add_executable(consumer consumer.cpp)
target_link_libraries(consumer PRIVATE meshpost::meshpost)
