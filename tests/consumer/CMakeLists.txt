# A C++ application built against an INSTALLED shapekit, the way a user's project would be:
#   cmake -S tests/consumer -B build-consumer -DCMAKE_PREFIX_PATH=<install prefix>
# tests/install/test_consumer.sh configures it against a staging prefix of `cmake --install`.
cmake_minimum_required(VERSION 3.20)
project(shapekit_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)

find_package(shapekit 0.7 REQUIRED)

add_executable(blend_bundle blend_bundle.cpp)
target_link_libraries(blend_bundle PRIVATE shapekit::shape)
