#pragma once
/// @file zlib_block.h
/// @brief Internal: one zlib stream (a block of VTK's vtkZLibDataCompressor) inflated into a
/// buffer of the size its header gives. libdeflate where the build found it (about twice
/// zlib's speed on VTK's blocks), else zlib's uncompress: the same bytes and the same verdicts.
#include <cstddef>
#include <memory>

namespace tetcast::detail {

enum class InflateStatus {
    Ok,        ///< exactly the expected bytes
    Overflow,  ///< the stream holds more than the expected bytes
    Bad,       ///< corrupt, truncated, a bad checksum, or fewer bytes than expected
};

/// Inflates zlib streams; one per thread (it keeps its tables between calls).
class ZlibInflater {
  public:
    ZlibInflater();
    ~ZlibInflater();
    ZlibInflater(const ZlibInflater&) = delete;
    ZlibInflater& operator=(const ZlibInflater&) = delete;

    /// Inflates the stream at [src, src + srcBytes) into exactly `dstBytes` at `dst`; bytes
    /// after the stream's end are ignored (as zlib's uncompress does).
    InflateStatus inflate(const void* src, std::size_t srcBytes, void* dst, std::size_t dstBytes);

  private:
    void* mState = nullptr;
};

}  // namespace tetcast::detail
