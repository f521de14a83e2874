#include <tetcast/io/detail/zlib_block.h>

#include <zlib.h>

#ifdef TETCAST_HAVE_LIBDEFLATE
#include <libdeflate.h>
#endif

namespace tetcast::detail {

#ifdef TETCAST_HAVE_LIBDEFLATE

ZlibInflater::ZlibInflater() : mState(libdeflate_alloc_decompressor()) {}

ZlibInflater::~ZlibInflater() {
    libdeflate_free_decompressor(static_cast<libdeflate_decompressor*>(mState));
}

InflateStatus ZlibInflater::inflate(const void* src, std::size_t srcBytes, void* dst,
                                    std::size_t dstBytes) {
    auto* d = static_cast<libdeflate_decompressor*>(mState);
    if (!d) {  // out of memory for the tables: zlib's way
        uLongf got = uLongf(dstBytes);
        const int rc = uncompress(static_cast<Bytef*>(dst), &got, static_cast<const Bytef*>(src),
                                  uLong(srcBytes));
        if (rc == Z_BUF_ERROR) return InflateStatus::Overflow;
        return rc == Z_OK && got == dstBytes ? InflateStatus::Ok : InflateStatus::Bad;
    }
    std::size_t got = 0;
    const libdeflate_result rc = libdeflate_zlib_decompress(d, src, srcBytes, dst, dstBytes, &got);
    if (rc == LIBDEFLATE_INSUFFICIENT_SPACE) return InflateStatus::Overflow;
    return rc == LIBDEFLATE_SUCCESS && got == dstBytes ? InflateStatus::Ok : InflateStatus::Bad;
}

#else

ZlibInflater::ZlibInflater() = default;
ZlibInflater::~ZlibInflater() = default;

InflateStatus ZlibInflater::inflate(const void* src, std::size_t srcBytes, void* dst,
                                    std::size_t dstBytes) {
    uLongf got = uLongf(dstBytes);
    const int rc =
        uncompress(static_cast<Bytef*>(dst), &got, static_cast<const Bytef*>(src), uLong(srcBytes));
    if (rc == Z_BUF_ERROR) return InflateStatus::Overflow;
    return rc == Z_OK && got == dstBytes ? InflateStatus::Ok : InflateStatus::Bad;
}

#endif

}  // namespace tetcast::detail
