# TETCAST_FUZZ=ON: the libFuzzer build (scripts/fuzz.sh, docs/fuzzing.md). Needs clang (Debian:
# clang-14 and libclang-rt-14-dev, which holds libFuzzer's runtime). Everything is compiled with
# coverage for libFuzzer plus ASan and UBSan (UBSan aborting on its first report), so that the
# libraries the harnesses call are instrumented; the harnesses link -fsanitize=fuzzer.
option(TETCAST_FUZZ "Build the libFuzzer harnesses with ASan and UBSan (clang only)" OFF)
if(TETCAST_FUZZ)
    if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
        message(FATAL_ERROR "TETCAST_FUZZ=ON needs clang (e.g. -DCMAKE_CXX_COMPILER=clang++-14 "
                            "-DCMAKE_C_COMPILER=clang-14); this is ${CMAKE_CXX_COMPILER_ID}")
    endif()
    add_compile_options(-fsanitize=fuzzer-no-link,address,undefined
                        -fno-sanitize-recover=undefined -fno-omit-frame-pointer -g)
    add_link_options(-fsanitize=address,undefined)
endif()
