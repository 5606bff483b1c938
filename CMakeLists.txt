cmake_minimum_required(VERSION 3.18)
project(snowtire LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

option(SNOWTIRE_NATIVE "Compile with -march=native (not portable: opt-in only)" OFF)
# also from the environment: SNOWTIRE_NATIVE=1 pip install .
if("$ENV{SNOWTIRE_NATIVE}" MATCHES "^(1|ON|on|TRUE|true|YES|yes)$")
  set(SNOWTIRE_NATIVE ON)
endif()

# cmeel-eigen installs Eigen under <site-packages>/cmeel.prefix, which
# find_package does not search by itself: turn every prefix entry that has
# one into a hint (ARCHITECTURE.md, known traps).
set(_eigen_hints "")
foreach(p IN LISTS CMAKE_PREFIX_PATH)
  if(EXISTS "${p}/cmeel.prefix")
    list(APPEND _eigen_hints "${p}/cmeel.prefix" "${p}/cmeel.prefix/share/eigen3/cmake")
  endif()
endforeach()
find_package(Python COMPONENTS Interpreter Development.Module REQUIRED)
execute_process(
  COMMAND "${Python_EXECUTABLE}" -c "import sysconfig; print(sysconfig.get_paths()['purelib'])"
  OUTPUT_VARIABLE _purelib OUTPUT_STRIP_TRAILING_WHITESPACE)
if(EXISTS "${_purelib}/cmeel.prefix")
  list(APPEND _eigen_hints "${_purelib}/cmeel.prefix" "${_purelib}/cmeel.prefix/share/eigen3/cmake")
endif()
find_package(Eigen3 3.3 REQUIRED NO_MODULE HINTS ${_eigen_hints})
message(STATUS "snowtire: Eigen3 from ${Eigen3_DIR}")

find_package(pybind11 CONFIG REQUIRED)
find_package(OpenMP COMPONENTS CXX)

file(GLOB SNOWTIRE_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cpp/src/*.cpp)
add_library(snowtire_core STATIC ${SNOWTIRE_CORE_SOURCES})
target_include_directories(snowtire_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/cpp/include)
target_link_libraries(snowtire_core PUBLIC Eigen3::Eigen)
target_compile_options(snowtire_core PRIVATE -O3 -fno-math-errno -Wall -Wextra)
if(SNOWTIRE_NATIVE)
  # PUBLIC: the bindings must see the same Eigen alignment (class layouts)
  target_compile_options(snowtire_core PUBLIC -march=native)
endif()
if(OpenMP_CXX_FOUND)
  target_link_libraries(snowtire_core PUBLIC OpenMP::OpenMP_CXX)
  target_compile_definitions(snowtire_core PUBLIC SNOWTIRE_HAVE_OPENMP=1)
endif()

file(GLOB SNOWTIRE_BINDING_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cpp/bindings/*.cpp)
pybind11_add_module(_core ${SNOWTIRE_BINDING_SOURCES})
target_link_libraries(_core PRIVATE snowtire_core)
target_compile_options(_core PRIVATE -O3)
install(TARGETS _core LIBRARY DESTINATION snowtire)
