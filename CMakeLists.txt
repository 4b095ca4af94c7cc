# The compiled core of extjac: Pinocchio's C++ API bound to Python with nanobind.
#
# Without a C++17 compiler the core is left out and extjac runs its Python
# implementation (the package itself is pure Python; extjac warns once at import).
cmake_minimum_required(VERSION 3.18)
project(extjac LANGUAGES NONE)

# The POLYCRANK description, laid out like an example-robot-data description
# package at the top of the repository, ships as package data.
install(DIRECTORY polycrank_description DESTINATION extjac/descriptions)

include(CheckLanguage)
check_language(CXX)
if(NOT CMAKE_CXX_COMPILER)
  message(WARNING "extjac: no C++ compiler found; installing without the compiled core "
                  "(install g++ or clang++ with C++17 support and reinstall for the fast path)")
  return()
endif()
enable_language(CXX)
include(CheckCXXSourceCompiles)
set(CMAKE_REQUIRED_FLAGS "-std=c++17")
check_cxx_source_compiles("#include <optional>\nint main() { std::optional<int> o{1}; return *o - 1; }"
                          EXTJAC_HAVE_CXX17)
unset(CMAKE_REQUIRED_FLAGS)
if(NOT EXTJAC_HAVE_CXX17)
  message(WARNING "extjac: ${CMAKE_CXX_COMPILER} does not compile C++17; installing without the compiled "
                  "core (install g++ >= 8 or clang++ >= 7 and reinstall for the fast path)")
  return()
endif()

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

find_package(Python 3.10 REQUIRED COMPONENTS Interpreter Development.Module)
execute_process(COMMAND "${Python_EXECUTABLE}" -m nanobind --cmake_dir
                OUTPUT_VARIABLE nanobind_ROOT OUTPUT_STRIP_TRAILING_WHITESPACE COMMAND_ERROR_IS_FATAL ANY)
find_package(nanobind CONFIG REQUIRED)

# Pinocchio, Eigen and Boost come from the cmeel prefix of the pin and cmeel-eigen wheels.
execute_process(COMMAND "${Python_EXECUTABLE}" -c "import cmeel, pathlib; print(pathlib.Path(cmeel.__file__).parent.parent / 'cmeel.prefix')"
                OUTPUT_VARIABLE EXTJAC_CMEEL_PREFIX OUTPUT_STRIP_TRAILING_WHITESPACE COMMAND_ERROR_IS_FATAL ANY)
find_path(EXTJAC_PINOCCHIO_INCLUDE pinocchio/algorithm/jacobian.hpp PATHS "${EXTJAC_CMEEL_PREFIX}/include" NO_DEFAULT_PATH)
find_path(EXTJAC_EIGEN_INCLUDE Eigen/Core PATHS "${EXTJAC_CMEEL_PREFIX}/include/eigen3" NO_DEFAULT_PATH)
find_library(EXTJAC_PINOCCHIO_LIB pinocchio_default PATHS "${EXTJAC_CMEEL_PREFIX}/lib" NO_DEFAULT_PATH)
find_library(EXTJAC_BOOST_SERIALIZATION boost_serialization PATHS "${EXTJAC_CMEEL_PREFIX}/lib" NO_DEFAULT_PATH)
foreach(var EXTJAC_PINOCCHIO_INCLUDE EXTJAC_EIGEN_INCLUDE EXTJAC_PINOCCHIO_LIB EXTJAC_BOOST_SERIALIZATION)
  if(NOT ${var})
    message(FATAL_ERROR "extjac: ${var} not found under ${EXTJAC_CMEEL_PREFIX} (the pin and cmeel-eigen "
                        "packages provide it: pip install pin cmeel-eigen)")
  endif()
endforeach()
execute_process(COMMAND "${Python_EXECUTABLE}" -c "import numpy; print(numpy.get_include())"
                OUTPUT_VARIABLE EXTJAC_NUMPY_INCLUDE OUTPUT_STRIP_TRAILING_WHITESPACE COMMAND_ERROR_IS_FATAL ANY)
execute_process(COMMAND "${Python_EXECUTABLE}" -c "import pinocchio; print(pinocchio.__version__)"
                OUTPUT_VARIABLE EXTJAC_PINOCCHIO_VERSION OUTPUT_STRIP_TRAILING_WHITESPACE COMMAND_ERROR_IS_FATAL ANY)

file(GLOB EXTJAC_CORE_SOURCES CONFIGURE_DEPENDS "${CMAKE_CURRENT_SOURCE_DIR}/core/src/*.cpp")
nanobind_add_module(_core NB_STATIC NOMINSIZE ${EXTJAC_CORE_SOURCES})
target_include_directories(_core PRIVATE "${CMAKE_CURRENT_SOURCE_DIR}/core/include")
target_include_directories(_core SYSTEM PRIVATE "${EXTJAC_PINOCCHIO_INCLUDE}" "${EXTJAC_EIGEN_INCLUDE}"
                           "${EXTJAC_NUMPY_INCLUDE}")
# The definitions Pinocchio's own CMake targets carry: they select its explicit
# template instantiations (linked from libpinocchio_default) and the Boost.MPL sizes
# its joint variant is compiled with.
target_compile_definitions(_core PRIVATE
  PINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION
  BOOST_MPL_LIMIT_LIST_SIZE=30 BOOST_MPL_LIMIT_VECTOR_SIZE=30 BOOST_MPL_CFG_NO_PREPROCESSED_HEADERS
  BOOST_FUSION_INVOKE_MAX_ARITY=12
  EXTJAC_PINOCCHIO_VERSION="${EXTJAC_PINOCCHIO_VERSION}")
target_link_libraries(_core PRIVATE "${EXTJAC_PINOCCHIO_LIB}" "${EXTJAC_BOOST_SERIALIZATION}")
target_compile_options(_core PRIVATE -Wall -Wno-deprecated-declarations)
# At run time the libraries are those of the installed pin wheel, beside extjac in site-packages.
set_target_properties(_core PROPERTIES INSTALL_RPATH "$ORIGIN/../cmeel.prefix/lib" BUILD_WITH_INSTALL_RPATH OFF)

option(EXTJAC_INPLACE "Put the built module into src/extjac (development builds)" OFF)
if(EXTJAC_INPLACE)
  set_target_properties(_core PROPERTIES LIBRARY_OUTPUT_DIRECTORY "${CMAKE_CURRENT_SOURCE_DIR}/src/extjac")
endif()
install(TARGETS _core LIBRARY DESTINATION extjac)
