# Three layers (docs/architecture.md):
#   ferro_engine: the services (simulation, neighbour search, tree, magnetics, surface, field
#                 lines, metrics) and the step's stages (stages/, built from stages/registry.cpp);
#   ferro_cli:    the run loop and the benchmark programs, on top of the engine;
#   ferro:        the command line (cli/main.cpp).
set(FERRO_ENGINE_SOURCES neighbor_search.cpp simulation.cpp state.cpp scene.cpp magnets.cpp magnetics.cpp
  fieldlines.cpp checkpoint.cpp surface.cpp dipole_tree.cpp accuracy_metrics.cpp spike_pattern.cpp
  stages/registry.cpp stages/sph_wcsph.cpp stages/sph_dfsph.cpp stages/magnetics_stages.cpp
  stages/seeds.cpp stages/spikes.cpp domain.cpp distributed.cpp dipole_let.cpp)
add_library(ferro_engine STATIC ${FERRO_ENGINE_SOURCES})
ferro_device_sources(neighbor_search.cpp magnetics.cpp fieldlines.cpp surface.cpp dipole_tree.cpp
  stages/sph_wcsph.cpp stages/sph_dfsph.cpp stages/magnetics_stages.cpp stages/seeds.cpp
  stages/spikes.cpp dipole_let.cpp)
target_link_libraries(ferro_engine PUBLIC ferro_io ferro_kernels ferro_options)
if(FERRO_MPI)  # only domain.cpp sees mpi.h (never nvcc)
  set_source_files_properties(domain.cpp PROPERTIES COMPILE_DEFINITIONS FERRO_HAVE_MPI)
  target_link_libraries(ferro_engine PRIVATE MPI::MPI_CXX)
endif()

set(FERRO_CLI_SOURCES cli/run.cpp cli/bench.cpp cli/bench_surface.cpp cli/bench_magnetics.cpp
  cli/bench_tree.cpp cli/bench_accuracy.cpp)
add_library(ferro_cli STATIC ${FERRO_CLI_SOURCES})
target_link_libraries(ferro_cli PUBLIC ferro_engine)
add_dependencies(ferro_cli ferro_git_rev)
target_include_directories(ferro_cli PRIVATE ${CMAKE_BINARY_DIR})
# bench accuracy finds scripts/accuracy_plot.py here.
target_compile_definitions(ferro_cli PRIVATE FERRO_SOURCE_DIR="${CMAKE_SOURCE_DIR}")

find_package(CLI11 CONFIG QUIET)
add_executable(ferro cli/main.cpp)
target_link_libraries(ferro PRIVATE ferro_cli)
if(CLI11_FOUND)
  target_link_libraries(ferro PRIVATE CLI11::CLI11)
endif()
set_target_properties(ferro PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
