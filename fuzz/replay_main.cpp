/// @file replay_main.cpp
/// @brief A standalone driver for the fuzz harnesses, for compilers without libFuzzer (the
/// normal gcc build, and the sanitizer build, which runs the same ctest entries):
///
///     fuzz_<harness>_replay [options] PATH...
///
/// runs every file under PATH (the seed corpus, the saved regressions) exactly, then
/// `--mutations N` deterministic mutations of them (bit flips, interesting integers and
/// floats written over the bytes, truncations, deleted and repeated chunks and lines,
/// numbers replaced by huge, negative or non-numeric tokens), stacked 1 to 4 deep. Mutation m
/// depends only on --seed, m and the sorted inputs, so a finding is reproduced by
/// `--only m`. A finding is an exception other than tetcast::Error, a crash or sanitizer
/// report, an input that runs over --timeout seconds, or an allocation over the limit
/// (large_allocation_guard.cpp); its input is saved as --artifacts/finding-<harness>-<m>,
/// and the exit status is 1. libFuzzer's own runs (coverage-guided) are scripts/fuzz.sh.
#include <fcntl.h>
#include <signal.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <typeinfo>
#include <vector>

#include "fuzz_target.h"

#if defined(__SANITIZE_ADDRESS__)
#define TETCAST_REPLAY_SANITIZED 1
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define TETCAST_REPLAY_SANITIZED 1
#endif
#endif
#ifdef TETCAST_REPLAY_SANITIZED
#include <sanitizer/common_interface_defs.h>
// One allocation over 2 GiB is a finding here as under libFuzzer's -malloc_limit_mb.
extern "C" const char* __asan_default_options() {
    return "max_allocation_size_mb=2048";
}
#endif

extern "C" __attribute__((weak)) int LLVMFuzzerInitialize(int* argc, char*** argv);

namespace fs = std::filesystem;

namespace {

// The input being run, for the crash handlers (which may only use what is set up here).
const std::uint8_t* gData = nullptr;
std::size_t gSize = 0;
char gWhat[1024] = "";
char gArtifact[4096] = "";

void say(const char* s) {
    if (write(STDERR_FILENO, s, std::strlen(s)) < 0) return;
}

void saveArtifact() {
    if (!gArtifact[0]) return;
    const int fd = open(gArtifact, O_WRONLY | O_CREAT | O_TRUNC, 0644);
    if (fd < 0) return;
    std::size_t done = 0;
    while (done < gSize) {
        const ssize_t n = write(fd, gData + done, gSize - done);
        if (n <= 0) break;
        done += std::size_t(n);
    }
    close(fd);
    say("replay: input saved as ");
    say(gArtifact);
    say("\n");
}

void onDeath() {
    say("replay: FINDING while running ");
    say(gWhat);
    say("\n");
    saveArtifact();
}

void onSignal(int sig) {
    say(sig == SIGALRM ? "replay: FINDING: timeout\n" : "replay: FINDING: fatal signal\n");
    onDeath();
    if (sig == SIGALRM) _exit(1);
    signal(sig, SIG_DFL);
    raise(sig);
}

/// splitmix64: a small, portable generator (the same mutations on every platform).
struct Rng {
    std::uint64_t s;
    std::uint64_t next() {
        std::uint64_t z = (s += 0x9e3779b97f4a7c15ull);
        z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
        z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
        return z ^ (z >> 31);
    }
    std::size_t below(std::size_t n) { return n ? std::size_t(next() % n) : 0; }
};

const char* const kTokens[] = {"-1",
                               "0",
                               "-0",
                               "1e400",
                               "-1e400",
                               "nan",
                               "-nan",
                               "inf",
                               "2147483647",
                               "2147483648",
                               "-2147483648",
                               "4294967295",
                               "4294967297",
                               "9223372036854775807",
                               "9223372036854775808",
                               "-9223372036854775808",
                               "18446744073709551615",
                               "1e300",
                               "1e-320",
                               "0x7fffffff",
                               "99999999999999999999999",
                               "3.5e38",
                               "1e12",
                               "65537",
                               "",
                               "abc"};
const std::uint64_t kInteresting[] = {0,
                                      1,
                                      0x7f,
                                      0x80,
                                      0xff,
                                      0x7fff,
                                      0x8000,
                                      0xffff,
                                      0x7fffffff,
                                      0x80000000,
                                      0xffffffff,
                                      0x100000000ull,
                                      0x7fc00000,
                                      0x7f800000,
                                      0xff800000,
                                      0x7ff8000000000000ull,
                                      0x7ff0000000000000ull,
                                      0x7fffffffffffffffull,
                                      0x8000000000000000ull,
                                      0xffffffffffffffffull};

bool isNumberChar(char c) {
    return (c >= '0' && c <= '9') || c == '-' || c == '+' || c == '.' || c == 'e' || c == 'E';
}

void mutateOnce(std::string& s, Rng& r, std::size_t maxLen) {
    const std::size_t n = s.size();
    switch (r.below(10)) {
        case 0:  // bit flip
            if (n) s[r.below(n)] ^= char(1u << r.below(8));
            break;
        case 1:  // random byte
            if (n) s[r.below(n)] = char(r.next());
            break;
        case 2: {  // an interesting integer or float, 1/2/4/8 bytes, either byte order
            if (!n) break;
            const std::size_t width = std::size_t(1) << r.below(4);
            const std::uint64_t v = kInteresting[r.below(std::size(kInteresting))];
            const bool big = r.below(2);
            const std::size_t at = r.below(n);
            for (std::size_t k = 0; k < width && at + k < n; ++k)
                s[at + k] = char(v >> (8 * (big ? width - 1 - k : k)));
            break;
        }
        case 3:  // truncation
            s.resize(r.below(n + 1));
            break;
        case 4: {  // deleted chunk
            if (!n) break;
            const std::size_t at = r.below(n), len = 1 + r.below(std::min<std::size_t>(n - at, 64));
            s.erase(at, len);
            break;
        }
        case 5: {  // a chunk repeated 1..16 times
            if (!n) break;
            const std::size_t at = r.below(n),
                              len = 1 + r.below(std::min<std::size_t>(n - at, 256));
            const std::string chunk = s.substr(at, len);
            std::string rep;
            for (std::size_t k = 1 + r.below(16); k; --k) rep += chunk;
            s.insert(r.below(n + 1), rep);
            break;
        }
        case 6:  // a token inserted
            s.insert(r.below(n + 1), kTokens[r.below(std::size(kTokens))]);
            break;
        case 7:
        case 8: {  // a number replaced by a token (text formats)
            if (!n) break;
            std::size_t at = r.below(n);
            while (at < n && !(s[at] >= '0' && s[at] <= '9')) ++at;
            if (at == n) break;
            std::size_t b = at, e = at;
            while (b > 0 && isNumberChar(s[b - 1])) --b;
            while (e < n && isNumberChar(s[e])) ++e;
            s.replace(b, e - b, kTokens[r.below(std::size(kTokens))]);
            break;
        }
        default: {  // a line deleted or duplicated, or a structural character written
            if (!n) break;
            const std::size_t at = r.below(n);
            const std::size_t b = s.rfind('\n', at), e = s.find('\n', at);
            const std::size_t lb = b == std::string::npos ? 0 : b + 1;
            const std::size_t le = e == std::string::npos ? n : e + 1;
            const std::size_t what = r.below(3);
            if (what == 0)
                s.erase(lb, le - lb);
            else if (what == 1)
                s.insert(le, s.substr(lb, le - lb));
            else
                s[at] = "{}[]<>\",:= \n#/\\\0"[r.below(16)];
            break;
        }
    }
    if (s.size() > maxLen) s.resize(maxLen);
}

std::string readFile(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
}

int usage() {
    std::fprintf(
        stderr,
        "usage: fuzz_HARNESS_replay [--mutations N] [--seed S] [--max-len BYTES]\n"
        "       [--timeout S] [--max-seconds S] [--only M] [--artifacts DIR] [--trace] PATH...\n");
    return 2;
}

}  // namespace

int main(int argc, char** argv) {
    long mutations = 1000, only = -1;
    std::uint64_t seed = 1;
    std::size_t maxLen = 1 << 20;
    unsigned timeout = 30;
    double maxSeconds = 0;
    bool trace = false;
    fs::path artifacts = ".";
    std::vector<fs::path> paths;
    const std::string harness = fs::path(argv[0]).filename().string();
    for (int i = 1; i < argc; ++i) {
        const std::string a = argv[i];
        auto value = [&]() -> std::string {
            if (i + 1 >= argc) std::exit(usage());
            return argv[++i];
        };
        if (a == "--mutations")
            mutations = std::stol(value());
        else if (a == "--seed")
            seed = std::stoull(value());
        else if (a == "--max-len")
            maxLen = std::stoul(value());
        else if (a == "--timeout")
            timeout = unsigned(std::stoul(value()));
        else if (a == "--max-seconds")
            maxSeconds = std::stod(value());
        else if (a == "--only")
            only = std::stol(value());
        else if (a == "--artifacts")
            artifacts = value();
        else if (a == "--trace")
            trace = true;
        else if (!a.empty() && a[0] == '-')
            return usage();
        else
            paths.push_back(a);
    }
    std::vector<fs::path> files;
    for (const fs::path& p : paths) {
        if (fs::is_directory(p)) {
            for (const auto& e : fs::recursive_directory_iterator(p))
                if (e.is_regular_file()) files.push_back(e.path());
        } else if (fs::is_regular_file(p)) {
            files.push_back(p);
        } else {
            std::fprintf(stderr, "%s: %s: no such file or directory\n", harness.c_str(), p.c_str());
            return 2;
        }
    }
    std::sort(files.begin(), files.end());
    if (files.empty()) {
        std::fprintf(stderr, "%s: no inputs\n", harness.c_str());
        return 2;
    }
    std::vector<std::string> inputs;
    for (const fs::path& f : files) {
        std::string s = readFile(f);
        if (s.size() > maxLen) s.resize(maxLen);
        inputs.push_back(std::move(s));
    }

#ifdef TETCAST_REPLAY_SANITIZED
    __sanitizer_set_death_callback(onDeath);
    for (int sig : {SIGABRT, SIGALRM}) signal(sig, onSignal);
#else
    for (int sig : {SIGSEGV, SIGBUS, SIGFPE, SIGILL, SIGABRT, SIGALRM}) signal(sig, onSignal);
#endif
    if (LLVMFuzzerInitialize) LLVMFuzzerInitialize(&argc, &argv);

    const auto start = std::chrono::steady_clock::now();
    auto elapsed = [&] {
        return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    };
    int findings = 0;
    long ran = 0;
    double slowest = 0;
    std::string slowestWhat;
    auto runOne = [&](const std::string& in, const std::string& what, const std::string& tag) {
        gData = reinterpret_cast<const std::uint8_t*>(in.data());
        gSize = in.size();
        std::snprintf(gWhat, sizeof gWhat, "%s", what.c_str());
        std::snprintf(gArtifact, sizeof gArtifact, "%s",
                      (artifacts / ("finding-" + harness + "-" + tag)).c_str());
        if (trace) std::fprintf(stderr, "replay: running %s\n", gWhat);
        const auto t0 = std::chrono::steady_clock::now();
        alarm(timeout);
        try {
            LLVMFuzzerTestOneInput(gData, gSize);
        } catch (const std::exception& e) {
            std::fprintf(stderr, "replay: FINDING: uncaught %s (%s) while running %s\n",
                         typeid(e).name(), e.what(), gWhat);
            saveArtifact();
            ++findings;
        } catch (...) {
            std::fprintf(stderr, "replay: FINDING: uncaught non-std exception while running %s\n",
                         gWhat);
            saveArtifact();
            ++findings;
        }
        alarm(0);
        const double dt =
            std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        if (dt > slowest) slowest = dt, slowestWhat = what;
        ++ran;
    };

    if (only < 0)
        for (std::size_t k = 0; k < inputs.size(); ++k)
            runOne(inputs[k], files[k].string(), "input" + std::to_string(k));
    long mutated = 0;
    for (long m = only < 0 ? 0 : only; m < (only < 0 ? mutations : only + 1); ++m) {
        if (maxSeconds > 0 && elapsed() > maxSeconds) break;
        const std::size_t k = std::size_t(m) % inputs.size();
        Rng r{seed * 0x100000001b3ull + std::uint64_t(m)};
        std::string s = inputs[k];
        for (std::size_t depth = 1 + r.below(4); depth; --depth) mutateOnce(s, r, maxLen);
        runOne(s, "mutation " + std::to_string(m) + " of " + files[k].string(),
               "mutation" + std::to_string(m));
        ++mutated;
    }
    std::printf(
        "%s: %zu inputs, %ld mutations (seed %llu), %d findings, %.1f s; slowest input "
        "%.3f s (%s)\n",
        harness.c_str(), only < 0 ? inputs.size() : std::size_t(0), mutated,
        static_cast<unsigned long long>(seed), findings, elapsed(), slowest, slowestWhat.c_str());
    if (mutated < mutations && only < 0)
        std::printf("%s: stopped after %ld of %ld mutations (--max-seconds %g)\n", harness.c_str(),
                    mutated, mutations, maxSeconds);
    return findings ? 1 : 0;
}
