# Test executables by label: test_*.cpp (unit), gpu_*.cpp (gpu), slow_*.cpp (slow),
# stability_*.cpp (stability; CI runs every label but gpu and slow).
find_package(GTest REQUIRED)
include(GoogleTest)

function(ferro_test_exe name label)
  file(GLOB srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${ARGN})
  if(NOT srcs)
    return()
  endif()
  add_executable(${name} ${srcs})
  target_link_libraries(${name} PRIVATE ferro_cli ferro_engine ferro_io ferro_kernels GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE FERRO_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
    FERRO_BINARY="$<TARGET_FILE:ferro>")
  add_dependencies(${name} ferro)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS "${label}"
    WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR})
endfunction()

ferro_test_exe(ferro_tests "unit" test_*.cpp)
ferro_test_exe(ferro_gpu_tests "gpu" gpu_*.cpp)
ferro_test_exe(ferro_slow_tests "slow" slow_*.cpp)
ferro_test_exe(ferro_stability_tests "stability" stability_*.cpp)

# One scene across MPI ranks (tests/mpi_split.cpp): the same program under 2 and 3 ranks (3:
# an uneven split). Oversubscribed (CI has 2 cores), one OpenMP thread a rank, and allowed to
# run as root (CI's containers), through Open MPI's environment (MPICH ignores it).
if(FERRO_MPI)
  add_executable(ferro_mpi_tests mpi_split.cpp)
  target_link_libraries(ferro_mpi_tests PRIVATE ferro_engine ferro_io ferro_kernels GTest::gtest)
  target_compile_definitions(ferro_mpi_tests PRIVATE FERRO_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  foreach(np 2 3)
    add_test(NAME MpiSplit.ranks${np} COMMAND ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} ${np}
      ${MPIEXEC_PREFLAGS} $<TARGET_FILE:ferro_mpi_tests> ${MPIEXEC_POSTFLAGS})
    set_tests_properties(MpiSplit.ranks${np} PROPERTIES LABELS "unit;mpi" TIMEOUT 600
      PROCESSORS ${np} ENVIRONMENT
      "OMP_NUM_THREADS=1;OMPI_MCA_rmaps_base_oversubscribe=1;OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1")
  endforeach()
  # One rank, no launcher: the split's own unit test runs, the rest skip.
  add_test(NAME MpiSplit.one_process COMMAND ferro_mpi_tests)
  set_tests_properties(MpiSplit.one_process PROPERTIES LABELS "unit" ENVIRONMENT OMP_NUM_THREADS=1)
endif()

# The droplet-oscillation sweep program (scripts/droplet_sweep.sh): a measurement, not a test.
add_executable(ferro_droplet_sweep droplet_sweep.cpp)
target_link_libraries(ferro_droplet_sweep PRIVATE ferro_engine ferro_io ferro_kernels)
target_include_directories(ferro_droplet_sweep PRIVATE ${CMAKE_SOURCE_DIR})

# The traction's ripple response at given spacings (scripts/traction_ripple.sh): a measurement.
add_executable(ferro_traction_ripple traction_ripple.cpp)
target_link_libraries(ferro_traction_ripple PRIVATE ferro_engine ferro_io ferro_kernels)
target_include_directories(ferro_traction_ripple PRIVATE ${CMAKE_SOURCE_DIR})
target_compile_definitions(ferro_traction_ripple PRIVATE FERRO_SOURCE_DIR="${CMAKE_SOURCE_DIR}")

# Our iso-extraction against VTK's vtkFlyingEdges3D on the same grid (needs VTK's FiltersCore).
if(FERRO_VTK)
  find_package(VTK COMPONENTS CommonCore CommonDataModel FiltersCore QUIET)
  if(VTK_FOUND AND TARGET VTK::FiltersCore)
    ferro_test_exe(ferro_vtk_surface_tests "unit" vtk_surface.cpp)
    target_link_libraries(ferro_vtk_surface_tests PRIVATE VTK::CommonCore VTK::CommonDataModel
      VTK::FiltersCore)
  endif()
endif()

# Script-driven tests (CLI behaviour, ParaView loading) are added by tests/cli/CMakeLists.txt.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/cli/CMakeLists.txt)
  add_subdirectory(cli)
endif()

# Every path cited in README.md, docs/, cases/README.md, comments and scripts exists; and the
# check does find a dead one (--self-test: a made-up tree with one live and one dead path).
find_package(Python3 COMPONENTS Interpreter QUIET)
if(Python3_Interpreter_FOUND)
  add_test(NAME DocPaths.NoDeadPath COMMAND Python3::Interpreter
    ${CMAKE_SOURCE_DIR}/scripts/check_paths.py)
  add_test(NAME DocPaths.FindsADeadPath COMMAND Python3::Interpreter
    ${CMAKE_SOURCE_DIR}/scripts/check_paths.py --self-test)
  # The docs' measured tables are the ones their results files in docs/data/ give.
  add_test(NAME DocTables.MatchTheirData COMMAND Python3::Interpreter
    ${CMAKE_SOURCE_DIR}/scripts/doc_tables.py --check)
  set_tests_properties(DocPaths.NoDeadPath DocPaths.FindsADeadPath DocTables.MatchTheirData
    PROPERTIES LABELS unit)
endif()
