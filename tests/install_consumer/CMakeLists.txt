# A project of a user's that builds against an installed pemcal
# (find_package(pemcal CONFIG)); .ci/run builds and runs it against the
# tree `cmake --install` wrote. See docs/development.md, "Install as a package".
cmake_minimum_required(VERSION 3.18)
project(pemcal_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
find_package(pemcal 0.1 CONFIG REQUIRED)
add_executable(consumer consumer.cc)
target_link_libraries(consumer PRIVATE pemcal::app)
