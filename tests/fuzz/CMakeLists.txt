# libFuzzer target for the case parser (clang only): -DFERRO_FUZZ=ON -DCMAKE_CXX_COMPILER=clang++
add_executable(fuzz_case fuzz_case.cpp)
target_link_libraries(fuzz_case PRIVATE ferro_io)
target_compile_options(fuzz_case PRIVATE -fsanitize=fuzzer,address,undefined)
target_link_options(fuzz_case PRIVATE -fsanitize=fuzzer,address,undefined)
