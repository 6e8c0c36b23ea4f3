set(FERRO_ENGINE_SOURCES neighbor_search.cpp sph_wcsph.cpp sph_dfsph.cpp simulation.cpp scene.cpp run.cpp
  bench.cpp bench_surface.cpp magnets.cpp magnetics.cpp magnetics_stages.cpp fieldlines.cpp bench_magnetics.cpp
  checkpoint.cpp surface.cpp seeds.cpp spikes.cpp dipole_tree.cpp bench_tree.cpp bench_accuracy.cpp
  accuracy_metrics.cpp)
add_library(ferro_engine STATIC ${FERRO_ENGINE_SOURCES})
ferro_device_sources(neighbor_search.cpp sph_wcsph.cpp sph_dfsph.cpp magnetics.cpp magnetics_stages.cpp
  fieldlines.cpp surface.cpp seeds.cpp spikes.cpp dipole_tree.cpp)
target_link_libraries(ferro_engine PUBLIC ferro_io ferro_kernels ferro_options)
add_dependencies(ferro_engine ferro_git_rev)
target_include_directories(ferro_engine PRIVATE ${CMAKE_BINARY_DIR})
# bench accuracy finds scripts/accuracy_plot.py here.
target_compile_definitions(ferro_engine PRIVATE FERRO_SOURCE_DIR="${CMAKE_SOURCE_DIR}")

find_package(CLI11 CONFIG QUIET)
add_executable(ferro main.cpp)
target_link_libraries(ferro PRIVATE ferro_engine)
if(CLI11_FOUND)
  target_link_libraries(ferro PRIVATE CLI11::CLI11)
endif()
set_target_properties(ferro PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR})
