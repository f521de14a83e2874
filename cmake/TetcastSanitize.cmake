# TETCAST_SANITIZE: a sanitizer build (scripts/sanitize.sh: -DTETCAST_SANITIZE=address,undefined
# in build-asan/). Every target of this project is compiled and linked with -fsanitize=<list>,
# so the tests and the tool run instrumented; third-party libraries stay as Debian built them.
# The run-time options and suppressions come from the environment (scripts/sanitizers/).
set(TETCAST_SANITIZE "" CACHE STRING
    "Sanitizers to build with, as for -fsanitize= (e.g. address,undefined); empty: none")
if(TETCAST_SANITIZE)
    if(TETCAST_FUZZ)
        message(FATAL_ERROR "TETCAST_FUZZ already builds with ASan and UBSan; leave TETCAST_SANITIZE empty")
    endif()
    if(NOT CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
        message(FATAL_ERROR "TETCAST_SANITIZE needs GCC or Clang")
    endif()
    # Frame pointers for whole stacks in reports; -g1 for their file:line (line tables only,
    # cheap to compile next to OpenVDB's templates).
    add_compile_options(-fsanitize=${TETCAST_SANITIZE} -fno-omit-frame-pointer -g1)
    add_link_options(-fsanitize=${TETCAST_SANITIZE})
    message(STATUS "tetcast: sanitizers ${TETCAST_SANITIZE}")
endif()
