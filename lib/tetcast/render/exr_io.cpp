#include <tetcast/render/exr_io.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <thread>
#include <vector>

#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>
#include <ImfOutputFile.h>
#include <ImfStringAttribute.h>
#include <ImfThreading.h>
#include <png.h>

#include <tetcast/core/atomic_file.h>
#include <tetcast/core/error.h>
#include <tetcast/render/detail/exr_header_check.h>

namespace tetcast {

void writeExr(const std::string& path, const Image& image,
              const std::map<std::string, std::string>& attributes) {
    if (image.width <= 0 || image.height <= 0) fail<IoError>(path, ": cannot write an empty image");
    writeFileAtomically(path, [&](const std::string& tmp) {
        try {
            Imf::Header hdr(image.width, image.height);
            hdr.compression() = Imf::ZIP_COMPRESSION;
            static const char* kRgba[4] = {"R", "G", "B", "A"};
            for (const char* c : kRgba) hdr.channels().insert(c, Imf::Channel(Imf::FLOAT));
            for (const auto& [name, data] : image.extra)
                hdr.channels().insert(name, Imf::Channel(Imf::FLOAT));
            for (const auto& [k, v] : attributes) hdr.insert(k, Imf::StringAttribute(v));
            Imf::FrameBuffer fb;
            const std::size_t xs = 4 * sizeof(float), ys = xs * std::size_t(image.width);
            char* base = reinterpret_cast<char*>(const_cast<float*>(image.rgba.data()));
            for (int c = 0; c < 4; ++c)
                fb.insert(kRgba[c], Imf::Slice(Imf::FLOAT, base + c * sizeof(float), xs, ys));
            for (const auto& [name, data] : image.extra)
                fb.insert(
                    name,
                    Imf::Slice(Imf::FLOAT, reinterpret_cast<char*>(const_cast<float*>(data.data())),
                               sizeof(float), sizeof(float) * std::size_t(image.width)));
            // ZIP blocks (16 lines) are compressed on OpenEXR's pool: the same bytes, on every
            // core (single-threaded, a 1024^2 frame took longer to write than to render).
            static const int kThreads = [] {
                const int n = std::max(1, int(std::thread::hardware_concurrency()));
                Imf::setGlobalThreadCount(n);
                return n;
            }();
            Imf::OutputFile out(tmp.c_str(), hdr, kThreads);
            out.setFrameBuffer(fb);
            out.writePixels(image.height);
        } catch (const std::exception& e) {
            fail<IoError>(path, ": cannot write EXR: ", e.what());
        }
    });
}

namespace {
// OpenEXR sizes its line buffers and offset tables by a header's data window before reading
// a pixel; its own sanity check bounds the window once a maximum is set (process-wide).
void limitExrHeaders() {
    static const bool once = [] {
        Imf::Header::setMaxImageSize(65536, 65536);
        Imf::Header::setMaxTileSize(65536, 65536);
        return true;
    }();
    (void)once;
}
}  // namespace

Image readExr(const std::string& path, std::map<std::string, std::string>* attributes) {
    limitExrHeaders();
    detail::checkExrHeaderLayout(path);
    try {
        Imf::InputFile in(path.c_str());
        const Imath::Box2i dw = in.header().dataWindow();
        // The window comes from the file: bound it before allocating (2^28 pixels, as scenes).
        const std::int64_t w64 = std::int64_t(dw.max.x) - dw.min.x + 1,
                           h64 = std::int64_t(dw.max.y) - dw.min.y + 1;
        if (w64 < 1 || h64 < 1 || w64 * h64 > (std::int64_t(1) << 28))
            fail<IoError>(path, ": EXR data window ", w64, "x", h64, " is empty or too large");
        const int w = int(w64), h = int(h64);
        Image img(w, h);
        Imf::FrameBuffer fb;
        const std::size_t xs = 4 * sizeof(float), ys = xs * std::size_t(w);
        char* base = reinterpret_cast<char*>(img.rgba.data()) -
                     (std::ptrdiff_t(dw.min.x) * std::ptrdiff_t(xs) +
                      std::ptrdiff_t(dw.min.y) * std::ptrdiff_t(ys));
        static const char* kRgba[4] = {"R", "G", "B", "A"};
        for (int c = 0; c < 4; ++c)
            fb.insert(kRgba[c], Imf::Slice(Imf::FLOAT, base + c * sizeof(float), xs, ys, 1, 1,
                                           c == 3 ? 1.0 : 0.0));
        const Imf::ChannelList& ch = in.header().channels();
        for (auto it = ch.begin(); it != ch.end(); ++it) {
            const std::string name = it.name();
            if (name == "R" || name == "G" || name == "B" || name == "A") continue;
            auto& data = img.extra[name];
            data.assign(std::size_t(w) * std::size_t(h), 0.f);
            char* b = reinterpret_cast<char*>(data.data()) -
                      (std::ptrdiff_t(dw.min.x) + std::ptrdiff_t(dw.min.y) * w) *
                          std::ptrdiff_t(sizeof(float));
            fb.insert(name,
                      Imf::Slice(Imf::FLOAT, b, sizeof(float), sizeof(float) * std::size_t(w)));
        }
        in.setFrameBuffer(fb);
        in.readPixels(dw.min.y, dw.max.y);
        if (attributes) {
            for (auto it = in.header().begin(); it != in.header().end(); ++it)
                if (const auto* s = dynamic_cast<const Imf::StringAttribute*>(&it.attribute()))
                    (*attributes)[it.name()] = s->value();
        }
        return img;
    } catch (const Error&) {
        throw;
    } catch (const std::exception& e) {
        fail<IoError>(path, ": cannot read EXR: ", e.what());
    }
}

bool isCompleteExr(const std::string& path) {
    // InputFile::isComplete() only checks the offset table; a file cut inside its pixel data
    // passes it. Decoding every pixel is the real test.
    try {
        readExr(path);
        return true;
    } catch (const std::exception&) {
        return false;
    }
}

bool isCompleteExr(const std::string& path, int width, int height) {
    limitExrHeaders();
    try {
        detail::checkExrHeaderLayout(path);
        const Imath::Box2i dw = Imf::InputFile(path.c_str()).header().dataWindow();
        if (std::int64_t(dw.max.x) - dw.min.x + 1 != width ||
            std::int64_t(dw.max.y) - dw.min.y + 1 != height)
            return false;
    } catch (const std::exception&) {
        return false;
    }
    return isCompleteExr(path);
}

void writePngPreview(const std::string& path, const Image& image, double exposure) {
    const int w = image.width, h = image.height;
    std::vector<unsigned char> rgb(std::size_t(w) * std::size_t(h) * 3);
    auto srgb = [&](double x) {
        x = std::clamp(x * exposure, 0.0, 1.0);
        x = x <= 0.0031308 ? 12.92 * x : 1.055 * std::pow(x, 1.0 / 2.4) - 0.055;
        return static_cast<unsigned char>(std::lround(x * 255.0));
    };
    for (std::size_t p = 0; p < std::size_t(w) * std::size_t(h); ++p)
        for (int c = 0; c < 3; ++c)
            rgb[p * 3 + std::size_t(c)] = srgb(image.rgba[p * 4 + std::size_t(c)]);
    writeFileAtomically(path, [&](const std::string& tmp) {
        std::FILE* fp = std::fopen(tmp.c_str(), "wb");
        if (!fp) fail<IoError>(path, ": cannot open for writing");
        png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
        png_infop info = png ? png_create_info_struct(png) : nullptr;
        if (!png || !info || setjmp(png_jmpbuf(png))) {
            png_destroy_write_struct(&png, &info);
            std::fclose(fp);
            fail<IoError>(path, ": PNG encoding failed");
        }
        png_init_io(png, fp);
        png_set_IHDR(png, info, png_uint_32(w), png_uint_32(h), 8, PNG_COLOR_TYPE_RGB,
                     PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
        png_write_info(png, info);
        for (int j = 0; j < h; ++j) png_write_row(png, &rgb[std::size_t(j) * std::size_t(w) * 3]);
        png_write_end(png, nullptr);
        png_destroy_write_struct(&png, &info);
        if (std::fclose(fp) != 0) fail<IoError>(path, ": write failed");
    });
}

}  // namespace tetcast
