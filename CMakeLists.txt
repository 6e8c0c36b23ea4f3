cmake_minimum_required(VERSION 3.25)
project(ferro VERSION 0.1.0 LANGUAGES C CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

set(FERRO_CUDA AUTO CACHE STRING "CUDA backend: AUTO (on when nvcc is found), ON or OFF")
set_property(CACHE FERRO_CUDA PROPERTY STRINGS AUTO ON OFF)
option(FERRO_VTK "Write output with the VTK library (built-in XML writer otherwise)" ON)
option(FERRO_HDF5 "HDF5 checkpoints" ON)
option(FERRO_FUZZ "libFuzzer target for the case parser (clang; io only)" OFF)
option(FERRO_TESTS "Build the tests" ON)
option(FERRO_MPI "One scene across MPI ranks (mpirun -np N ferro run; engine/domain.h)" ON)
# Fast math on the GPU (approximate division and sqrt): 1.43x on the support-3.5 dam break,
# CPU-vs-CUDA agreement unchanged (docs/benchmarks.md). The CPU build is unaffected.
option(FERRO_CUDA_FAST_MATH "nvcc --use_fast_math (approximate division and sqrt on the GPU)" ON)

# ---- CUDA ----
set(FERRO_HAVE_CUDA OFF)
if(NOT FERRO_CUDA STREQUAL "OFF")
  include(CheckLanguage)
  check_language(CUDA)
  if(CMAKE_CUDA_COMPILER)
    if(NOT DEFINED CMAKE_CUDA_ARCHITECTURES)
      set(CMAKE_CUDA_ARCHITECTURES 90)  # sm_90 machine code plus compute_90 PTX
    endif()
    enable_language(CUDA)
    set(CMAKE_CUDA_STANDARD 17)
    set(CMAKE_CUDA_STANDARD_REQUIRED ON)
    find_package(CUDAToolkit REQUIRED)
    set(FERRO_HAVE_CUDA ON)
  elseif(FERRO_CUDA STREQUAL "ON")
    message(FATAL_ERROR "FERRO_CUDA=ON but no CUDA compiler was found")
  endif()
endif()
message(STATUS "ferro: CUDA backend ${FERRO_HAVE_CUDA}")

# ---- Dependencies ----
find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)

if(FERRO_VTK)
  if(NOT VTK_DIR AND EXISTS /usr/lib/x86_64-linux-gnu/cmake/paraview-5.11/vtk)
    # Debian: the VTK inside paraview-dev keeps ParaView installable beside it.
    set(VTK_DIR /usr/lib/x86_64-linux-gnu/cmake/paraview-5.11/vtk)
  endif()
  find_package(VTK COMPONENTS CommonCore CommonDataModel IOXML)
  if(NOT VTK_FOUND)
    message(WARNING "VTK not found: using the built-in XML writer (set FERRO_VTK=OFF to silence)")
    set(FERRO_VTK OFF)
  endif()
endif()
if(FERRO_MPI)
  find_package(MPI COMPONENTS CXX)
  if(NOT MPI_CXX_FOUND)
    message(WARNING "MPI not found: one rank only (Debian: libopenmpi-dev)")
    set(FERRO_MPI OFF)
  endif()
endif()
message(STATUS "ferro: MPI ${FERRO_MPI}")
if(FERRO_HDF5)
  find_package(HDF5 COMPONENTS C)
  if(NOT HDF5_FOUND)
    message(WARNING "HDF5 not found: checkpoints disabled")
    set(FERRO_HDF5 OFF)
  endif()
endif()

# ---- Common compile settings ----
add_library(ferro_options INTERFACE)
target_include_directories(ferro_options INTERFACE ${CMAKE_CURRENT_SOURCE_DIR})
# -fno-math-errno: nothing reads errno, and without it sqrtf must be able to set errno, which
# keeps GCC from vectorizing any loop that takes a square root (the CPU tree sweep runs 4x
# slower without it). -fno-trapping-math: nothing enables floating-point traps, and while they
# are possible GCC will not compute both sides of a select (the surface splat's cubic-spline row
# loop stays scalar). IEEE results are unchanged by either.
target_compile_options(ferro_options INTERFACE
  $<$<COMPILE_LANGUAGE:CXX>:-Wall -Wextra -fno-math-errno -fno-trapping-math>
  $<$<COMPILE_LANGUAGE:CUDA>:--extended-lambda --expt-relaxed-constexpr -Xcompiler=-Wall,-Wextra,-fopenmp,-fno-math-errno,-fno-trapping-math
  -diag-suppress=20012>)
target_link_libraries(ferro_options INTERFACE OpenMP::OpenMP_CXX Eigen3::Eigen)
if(FERRO_HAVE_CUDA AND FERRO_CUDA_FAST_MATH)
  target_compile_options(ferro_options INTERFACE $<$<COMPILE_LANGUAGE:CUDA>:--use_fast_math>)
endif()
if(FERRO_HAVE_CUDA)
  target_compile_definitions(ferro_options INTERFACE FERRO_HAVE_CUDA)
  target_link_libraries(ferro_options INTERFACE CUDA::cudart)
endif()

# Run-time sources that hold parallel_for lambdas: compiled by nvcc when CUDA is on.
function(ferro_device_sources)
  if(FERRO_HAVE_CUDA)
    set_source_files_properties(${ARGN} PROPERTIES LANGUAGE CUDA)
  endif()
endfunction()

# The revision is read at every build (scripts/git_rev.cmake writes git_rev.h only when it
# changes). Where the tree has no .git (the GPU machine's copy), pass -DFERRO_GIT_REV=...
set(FERRO_GIT_REV "" CACHE STRING "Revision to report (overrides git; for copies of the tree)")
add_custom_target(ferro_git_rev
  COMMAND ${CMAKE_COMMAND} -DSRC=${CMAKE_CURRENT_SOURCE_DIR} -DOUT=${CMAKE_BINARY_DIR}/git_rev.h
          -DFALLBACK=${FERRO_GIT_REV} -P ${CMAKE_CURRENT_SOURCE_DIR}/scripts/git_rev.cmake
  BYPRODUCTS ${CMAKE_BINARY_DIR}/git_rev.h)

if(FERRO_FUZZ)
  # Only the parser is fuzzed: build io (and what it needs) with the sanitizers, nothing else.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -g)
  add_link_options(-fsanitize=address,undefined)
  add_subdirectory(kernels)
  add_subdirectory(io)
  add_subdirectory(tests/fuzz)
  return()
endif()
add_subdirectory(kernels)
add_subdirectory(io)
add_subdirectory(engine)

if(FERRO_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
