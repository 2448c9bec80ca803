# A consumer of the installed package: find_package(sweepls) and the
# namespaced target must be enough to build and run against the library.
cmake_minimum_required(VERSION 3.21)
project(sweepls_consumer LANGUAGES C)
find_package(sweepls REQUIRED)
add_executable(consumer consumer.c)
target_link_libraries(consumer PRIVATE sweepls::sweepls)
