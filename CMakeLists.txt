cmake_minimum_required(VERSION 3.25)
project(ISPH VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

# x86-64-v3 (AVX2 + FMA) is portable across the machines this project runs on;
# ISPH_NATIVE=ON tunes for the build host instead, with 256-bit vectors: on this project's AMD
# EPYC (AVX-512) 512-bit vectors made the full hydro step slower than x86-64-v3, 256-bit ones
# (with AVX-512's 32 registers) 5% faster (docs/BENCHMARKS.md, session 21).
option(ISPH_NATIVE "Compile with -march=native -mprefer-vector-width=256" OFF)
option(ISPH_OPT_REPORT "Print the compiler's vectorisation report for hot loops" OFF)
if(ISPH_NATIVE)
  set(ISPH_ARCH_FLAGS -march=native -mprefer-vector-width=256)
else()
  set(ISPH_ARCH_FLAGS -march=x86-64-v3)
endif()

find_package(OpenMP REQUIRED)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(tomlplusplus REQUIRED)
find_package(CLI11 REQUIRED)
find_package(fmt REQUIRED)
find_package(spdlog REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(FFTW3 REQUIRED IMPORTED_TARGET fftw3 fftw3f)
find_package(GSL REQUIRED)

# ---- the library: one static library per concern (folder under src/), explicit dependencies,
# so that a test builds and links only what it needs ----
function(isph_module name)
  cmake_parse_arguments(M "" "" "DIRS;DEPS" ${ARGN})
  set(srcs)
  foreach(d ${M_DIRS})
    file(GLOB_RECURSE s CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/${d}/*.cpp)
    list(APPEND srcs ${s})
  endforeach()
  if(NOT srcs)  # a concern with headers only so far
    add_library(isph_${name} INTERFACE)
    target_include_directories(isph_${name} INTERFACE ${PROJECT_SOURCE_DIR}/src)
    target_link_libraries(isph_${name} INTERFACE ${M_DEPS})
    return()
  endif()
  add_library(isph_${name} STATIC ${srcs})
  target_include_directories(isph_${name} PUBLIC ${PROJECT_SOURCE_DIR}/src)
  target_link_libraries(isph_${name} PUBLIC ${M_DEPS})
  if(ISPH_OPT_REPORT)
    target_compile_options(isph_${name} PRIVATE -fopt-info-vec-optimized)
  endif()
endfunction()

add_library(isph_flags INTERFACE)
# -fno-math-errno -fno-trapping-math: sqrt need not set errno and floating-point operations are
# assumed not to trap (nothing here reads errno or enables FP traps). Neither changes the value
# of any operation, but without them GCC 12 if-converts no comparison or sqrt inside an
# `omp simd` loop, and every neighbour and tree loop ran scalar (the -fopt-info report's
# "loop vectorized" lines were the reduction set-up, the loop itself "control flow in loop").
target_compile_options(isph_flags INTERFACE ${ISPH_ARCH_FLAGS} -fno-math-errno -fno-trapping-math -Wall -Wextra)
target_link_libraries(isph_flags INTERFACE OpenMP::OpenMP_CXX fmt::fmt spdlog::spdlog)

add_library(isph_hdf5 INTERFACE)
target_include_directories(isph_hdf5 SYSTEM INTERFACE ${HDF5_C_INCLUDE_DIRS})
target_link_libraries(isph_hdf5 INTERFACE ${HDF5_C_LIBRARIES})

add_library(isph_fftw INTERFACE)
target_link_libraries(isph_fftw INTERFACE PkgConfig::FFTW3)
find_library(FFTW3_OMP_LIB fftw3_omp)
if(FFTW3_OMP_LIB)
  target_link_libraries(isph_fftw INTERFACE ${FFTW3_OMP_LIB})
endif()

isph_module(core      DIRS core              DEPS isph_flags tomlplusplus::tomlplusplus)
isph_module(kernels   DIRS kernels           DEPS isph_core)
isph_module(eos       DIRS eos               DEPS isph_core)
isph_module(tree      DIRS tree              DEPS isph_core)
isph_module(hydro     DIRS hydro             DEPS isph_tree isph_kernels isph_eos)
isph_module(io        DIRS io                DEPS isph_core isph_eos isph_hdf5)
isph_module(cosmology DIRS cosmology         DEPS isph_core GSL::gsl)
isph_module(gravity   DIRS gravity           DEPS isph_tree isph_fftw)
isph_module(external  DIRS external          DEPS isph_core)
isph_module(ics       DIRS ics               DEPS isph_hydro isph_cosmology isph_io isph_fftw GSL::gsl)
# Radiative gas physics of Sect. 2.4 (cooling, star formation, supernova feedback): the source
# terms of eq. (21) and the star particles, shared by the engine and the analysis.
isph_module(physics   DIRS physics           DEPS isph_tree isph_kernels isph_eos)
isph_module(integrate DIRS integrate         DEPS isph_physics isph_hydro isph_gravity isph_cosmology isph_io isph_ics isph_external)
isph_module(analysis  DIRS analysis          DEPS isph_physics isph_hydro isph_io isph_cosmology isph_external isph_fftw GSL::gsl)
isph_module(halos     DIRS halos             DEPS isph_analysis)

add_library(isph_lib INTERFACE)
target_link_libraries(isph_lib INTERFACE isph_halos isph_analysis isph_integrate isph_physics isph_external isph_gravity isph_cosmology isph_hydro isph_io isph_ics isph_tree isph_kernels isph_eos isph_core)

# ---- the command line: one file per subcommand ----
file(GLOB ISPH_APP_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/apps/isph/*.cpp)
add_executable(isph ${ISPH_APP_SOURCES})
target_link_libraries(isph PRIVATE isph_lib CLI11::CLI11)
target_include_directories(isph PRIVATE ${PROJECT_SOURCE_DIR})
set_target_properties(isph PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})

# ---- tests: registered in tests/CMakeLists.txt with the modules each one needs ----
enable_testing()
find_package(GTest REQUIRED)
include(GoogleTest)
add_subdirectory(tests)

# ---- benchmarks ----
find_package(benchmark REQUIRED)
file(GLOB ISPH_BENCHES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/bench/bench_*.cpp)
foreach(src ${ISPH_BENCHES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE isph_lib benchmark::benchmark)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bench)
endforeach()
