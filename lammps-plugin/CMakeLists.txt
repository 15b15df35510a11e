# SPDX-License-Identifier: GPL-2.0-or-later
# pyhidem LAMMPS plugin: bond_style hidem/beam and fix buoyancy.
#
# Three ways to find the LAMMPS headers, tried in this order:
#   -D LAMMPS_SOURCE_DIR=/path/to/lammps/src   a LAMMPS source tree (any build)
#   -D LAMMPS_DIR=/prefix/lib/cmake/LAMMPS      an installed LAMMPSConfig.cmake
#   (neither)                                   the PyPI `lammps` wheel of the
#                                               Python that runs CMake
# The plugin is not linked against liblammps: its symbols come from the `lmp`
# that loads it, as for every LAMMPS plugin on Linux.
cmake_minimum_required(VERSION 3.16)
# no version of its own: pyhidem's is written once, in pyhidem/__init__.py
project(hidemplugin LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(LAMMPS_SOURCE_DIR "" CACHE PATH "LAMMPS src/ folder (optional)")
set(LAMMPS_INTEGER_SIZES "LAMMPS_SMALLBIG" CACHE STRING
    "LAMMPS integer sizes: LAMMPS_SMALLBIG, LAMMPS_BIGBIG or LAMMPS_SMALLSMALL")
option(HIDEM_USE_MPI "Compile against MPI headers (off only for a serial STUBS LAMMPS)" ON)
# portable unless asked: `make install` turns it on for its own .venv
option(HIDEM_NATIVE "Optimise for the CPU that builds the plugin (-march=native); off: a portable build" OFF)

set(_lmp_inc "")
if(LAMMPS_SOURCE_DIR)
  if(NOT EXISTS "${LAMMPS_SOURCE_DIR}/bond.h")
    message(FATAL_ERROR "LAMMPS_SOURCE_DIR=${LAMMPS_SOURCE_DIR} holds no bond.h: give LAMMPS's src/ folder")
  endif()
  set(_lmp_inc "${LAMMPS_SOURCE_DIR}")
  message(STATUS "LAMMPS headers from the source tree ${_lmp_inc}")
else()
  # an installed LAMMPS only when asked for: the wheel's own LAMMPSConfig.cmake
  # wants an MPI that CMake cannot find, and the wheel is handled below
  if(LAMMPS_DIR)
    find_package(LAMMPS CONFIG REQUIRED)
  endif()
  if(LAMMPS_FOUND AND LAMMPS_INCLUDE_DIR)
    foreach(_d ${LAMMPS_INCLUDE_DIR})
      if(EXISTS "${_d}/lammps/bond.h")
        set(_lmp_inc "${_d}/lammps")
      elseif(EXISTS "${_d}/bond.h")
        set(_lmp_inc "${_d}")
      endif()
    endforeach()
  endif()
  if(NOT _lmp_inc)
    find_package(Python3 COMPONENTS Interpreter REQUIRED)
    execute_process(
      COMMAND "${Python3_EXECUTABLE}" -c
              "import os, lammps; print(os.path.join(os.path.dirname(lammps.__file__), 'include', 'lammps'))"
      OUTPUT_VARIABLE _py_inc OUTPUT_STRIP_TRAILING_WHITESPACE RESULT_VARIABLE _py_rc)
    if(_py_rc EQUAL 0 AND EXISTS "${_py_inc}/bond.h")
      set(_lmp_inc "${_py_inc}")
      # the mpich wheel puts mpi.h in the environment's include/
      execute_process(
        COMMAND "${Python3_EXECUTABLE}" -c "import sys; print(sys.prefix)"
        OUTPUT_VARIABLE _py_prefix OUTPUT_STRIP_TRAILING_WHITESPACE)
      if(EXISTS "${_py_prefix}/include/mpi.h")
        set(MPI_CXX_HEADER_DIR "${_py_prefix}/include")
      endif()
    endif()
  endif()
  if(NOT _lmp_inc)
    message(FATAL_ERROR "No LAMMPS headers found. Install the `lammps` wheel into this Python, "
                        "or pass -D LAMMPS_SOURCE_DIR=<lammps>/src or -D LAMMPS_DIR=<prefix>/lib/cmake/LAMMPS")
  endif()
  message(STATUS "LAMMPS headers from ${_lmp_inc}")
endif()

add_library(hidemplugin MODULE
  src/hidem_plugin.cpp
  src/bond_hidem_beam.cpp
  src/fix_hidem_beam_store.cpp
  src/hidem_special.cpp
  src/fix_buoyancy.cpp)
target_include_directories(hidemplugin PRIVATE "${_lmp_inc}")
target_compile_definitions(hidemplugin PRIVATE ${LAMMPS_INTEGER_SIZES} LAMMPS_PLUGIN_BUILD)
# only lammpsplugin_init is exported: two builds loaded into one process (an
# installed and a development copy) must not resolve each other's symbols
set_target_properties(hidemplugin PROPERTIES PREFIX "" SUFFIX ".so"
                      CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON)
target_compile_options(hidemplugin PRIVATE -Wall -Wextra -Wno-unused-parameter)

# the beam kernel is written for the vectoriser (#pragma omp simd, no OpenMP runtime)
include(CheckCXXCompilerFlag)
check_cxx_compiler_flag(-fopenmp-simd HIDEM_HAS_OMP_SIMD)
if(HIDEM_HAS_OMP_SIMD)
  target_compile_options(hidemplugin PRIVATE -fopenmp-simd -fno-math-errno)
  target_compile_definitions(hidemplugin PRIVATE HIDEM_OMP_SIMD)
endif()
if(HIDEM_NATIVE)
  check_cxx_compiler_flag(-march=native HIDEM_HAS_MARCH_NATIVE)
  if(HIDEM_HAS_MARCH_NATIVE)
    target_compile_options(hidemplugin PRIVATE -march=native)
    message(STATUS "hidemplugin: optimised for this CPU (-march=native); -D HIDEM_NATIVE=OFF for a portable build")
    # on an AVX-512 CPU, GCC's default of 256-bit vectors leaves the beam kernel
    # ~5 % slower (measured, bench/bench_bonds.py); harmless elsewhere
    check_cxx_compiler_flag(-mprefer-vector-width=512 HIDEM_HAS_VW512)
    if(HIDEM_HAS_VW512)
      target_compile_options(hidemplugin PRIVATE -mprefer-vector-width=512)
    endif()
  endif()
else()
  message(STATUS "hidemplugin: portable build; -D HIDEM_NATIVE=ON optimises for this CPU (-march=native)")
endif()

if(HIDEM_USE_MPI)
  if(MPI_CXX_HEADER_DIR)
    target_include_directories(hidemplugin PRIVATE "${MPI_CXX_HEADER_DIR}")
  else()
    find_package(MPI REQUIRED COMPONENTS CXX)
    target_include_directories(hidemplugin PRIVATE ${MPI_CXX_INCLUDE_DIRS})
  endif()
elseif(LAMMPS_SOURCE_DIR AND EXISTS "${LAMMPS_SOURCE_DIR}/STUBS/mpi.h")
  target_include_directories(hidemplugin PRIVATE "${LAMMPS_SOURCE_DIR}/STUBS")
endif()

# pip install . (scikit-build-core): the .so goes into the `pyhidem_lammps` package,
# whose directory the `lammps.plugins` entry point hands to `lmp`.
if(DEFINED SKBUILD_PLATLIB_DIR)
  install(TARGETS hidemplugin LIBRARY DESTINATION "${SKBUILD_PLATLIB_DIR}/pyhidem_lammps")
  install(FILES "${CMAKE_CURRENT_SOURCE_DIR}/python/__init__.py"
          DESTINATION "${SKBUILD_PLATLIB_DIR}/pyhidem_lammps")
  # (the deck templates are pyhidem's package data: pyproject.toml's wheel.packages)
else()
  include(GNUInstallDirs)
  install(TARGETS hidemplugin LIBRARY DESTINATION "${CMAKE_INSTALL_LIBDIR}/lammps/plugins")
endif()
