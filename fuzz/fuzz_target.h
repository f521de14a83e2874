#pragma once
/// @file fuzz_target.h
/// @brief What every fuzz harness shares: the libFuzzer entry points, the input as a temp file
/// (for readers that take only paths) and the rule that tetcast's typed exceptions are the
/// expected outcome of a malformed input.
///
/// A harness defines LLVMFuzzerTestOneInput and calls the reader inside expectTypedErrors():
/// an input that the reader accepts or refuses with a tetcast::Error is fine; any other
/// exception escapes to the driver (libFuzzer or replay_main.cpp), which reports it as a
/// finding, as it does crashes, sanitizer reports, timeouts and allocations over the limit.
#include <cstddef>
#include <cstdint>
#include <string>

#include <tetcast/core/error.h>

#include "large_allocation_guard.h"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size);
extern "C" int LLVMFuzzerInitialize(int* argc, char*** argv);

namespace tetcast::fuzz {

/// The input as a string (the readers that parse from memory take one).
inline std::string bytes(const std::uint8_t* data, std::size_t size) {
    return std::string(reinterpret_cast<const char*>(data), size);
}

/// Writes the input to this process's temp file ending in `extension` (".off", ...) and
/// returns its path: one file per process and extension, in $TETCAST_FUZZ_TMP, /dev/shm or
/// /tmp, removed at exit.
const std::string& inputFile(const std::uint8_t* data, std::size_t size,
                             const std::string& extension);

/// Runs `read`; a tetcast::Error (IoError, ValueError, ...) is the expected refusal of a
/// malformed input and is swallowed, anything else propagates.
template <typename F>
void expectTypedErrors(F&& read) {
    try {
        read();
    } catch (const tetcast::Error&) {
    }
}

/// Aborts with `what` (a broken invariant of the reader's result: a finding).
[[noreturn]] void invariantBroken(const std::string& what);

}  // namespace tetcast::fuzz
