# An outside project that uses the installed package (tests/packaging/install_consumer.sh builds it against
# a temporary prefix): find_package, link dfmrac::dfmrac, include the public headers.
cmake_minimum_required(VERSION 3.22)
project(dfmrac_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
find_package(dfmrac 0.2 REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE dfmrac::dfmrac)
