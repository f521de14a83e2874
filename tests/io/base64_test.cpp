#include <tetcast/io/detail/base64.h>

#include <random>
#include <string>

#include <gtest/gtest.h>

namespace tetcast {
namespace {

// Several megabytes (the decoder goes parallel past 2 MiB): random bytes in separately encoded
// parts, so padding sits inside the text, with line breaks and stray blanks between characters.
struct BigText {
    std::string bytes, text;
};

BigText bigText(unsigned seed) {
    std::mt19937 rng(seed);
    BigText b;
    const std::size_t sizes[] = {7, 1 << 20, 2, (3 << 20) + 1, 1, 5, (1 << 21) + 2, 3};
    std::string encoded;
    for (std::size_t n : sizes) {
        std::string part(n, '\0');
        for (char& c : part) c = char(rng() & 0xff);
        b.bytes += part;
        base64Append(part.data(), part.size(), encoded);
    }
    for (std::size_t i = 0; i < encoded.size(); ++i) {
        b.text += encoded[i];
        if (i % 76 == 75) b.text += '\n';
        if (rng() % 1000 == 0) b.text += "  \t";
    }
    return b;
}

TEST(Base64, LargeTextWithInnerPaddingDecodesToItsParts) {
    const BigText b = bigText(5);
    ASSERT_GT(b.text.size(), std::size_t(8) << 20);
    const auto out = base64Decode(b.text);
    ASSERT_TRUE(out.has_value());
    EXPECT_EQ(out->size(), b.bytes.size());
    EXPECT_TRUE(*out == b.bytes);
}

TEST(Base64, LargeTextReportsTheFirstBadCharacter) {
    BigText b = bigText(6);
    std::size_t at = b.text.size() * 3 / 4;
    while (b.text[at] == '\n' || b.text[at] == ' ' || b.text[at] == '\t' || b.text[at] == '=') ++at;
    b.text[at] = '*';
    b.text[b.text.size() - 10] = '!';  // a later one is not the one reported
    std::size_t bad = 0;
    EXPECT_FALSE(base64Decode(b.text, &bad).has_value());
    EXPECT_EQ(bad, at);
}

TEST(Base64, LargeTextReportsMisplacedPadding) {
    BigText b = bigText(7);
    // The first character of a group may not be '='.
    std::size_t chars = 0, at = 0;
    for (std::size_t i = 0; i < b.text.size(); ++i) {
        const char c = b.text[i];
        if (c == '\n' || c == ' ' || c == '\t') continue;
        if (chars % 4 == 0 && i > b.text.size() / 2 && c != '=') {
            at = i;
            break;
        }
        ++chars;
    }
    b.text[at] = '=';
    std::size_t bad = 0;
    EXPECT_FALSE(base64Decode(b.text, &bad).has_value());
    EXPECT_EQ(bad, at);
    // A text cut inside a group.
    BigText c = bigText(8);
    c.text.pop_back();
    while (c.text.back() == '\n' || c.text.back() == ' ' || c.text.back() == '\t')
        c.text.pop_back();
    c.text.pop_back();
    EXPECT_FALSE(base64Decode(c.text).has_value());
}

}  // namespace
}  // namespace tetcast
