cmake_minimum_required(VERSION 3.25)
project(echoslice VERSION 0.1.0 LANGUAGES CXX)

# Every dependency comes from a Debian 12 package; scripts/install-deps.sh installs them.
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(ECHOSLICE_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(ECHOSLICE_WERROR "Treat warnings in echoslice's own code as errors" ON)
option(ECHOSLICE_BUILD_TESTS "Build the test suite" ON)

list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(EchosliceTargetDefaults)

find_package(glm REQUIRED)
find_package(fmt REQUIRED)
find_package(spdlog REQUIRED)
find_package(tomlplusplus REQUIRED)
# Debian 12's OpenImageIOConfig.cmake names /usr/include/opencv4 and Imath target files
# that its packages do not install; its pkg-config file is correct.
find_package(PkgConfig REQUIRED)
pkg_check_modules(OpenImageIO REQUIRED IMPORTED_TARGET OpenImageIO)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(ZLIB REQUIRED)
find_package(pugixml REQUIRED)
find_package(Boost 1.74 REQUIRED)  # Asio (header-only)
find_package(Threads REQUIRED)
# Debian's OpenIGTLink 1.11 config sets variables only (no targets; the library in /usr/lib).
find_package(OpenIGTLink REQUIRED)
find_library(OpenIGTLink_LIBRARY OpenIGTLink HINTS ${OpenIGTLink_LIBRARY_DIRS} REQUIRED)
add_library(OpenIGTLink::OpenIGTLink INTERFACE IMPORTED)
target_include_directories(OpenIGTLink::OpenIGTLink SYSTEM INTERFACE ${OpenIGTLink_INCLUDE_DIRS})
target_link_libraries(OpenIGTLink::OpenIGTLink INTERFACE ${OpenIGTLink_LIBRARY})

add_subdirectory(io)
add_subdirectory(filter)
add_subdirectory(reconstruction)
add_subdirectory(render)
add_subdirectory(daemon)
add_subdirectory(viewer)

if(ECHOSLICE_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
