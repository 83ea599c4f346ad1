// PNG out and back in: every pixel survives; what is not a PNG we write is refused by name.
#include <gtest/gtest.h>

#include "medspring/core/error.hpp"
#include "medspring/core/png.hpp"

using namespace medspring;

TEST(Png, EncodedImagesDecodeToTheSamePixels) {
  RgbImage im(37, 21);
  for (int y = 0; y < im.height; ++y)
    for (int x = 0; x < im.width; ++x)
      im.set(x, y, static_cast<std::uint8_t>(7 * x), static_cast<std::uint8_t>(11 * y),
             static_cast<std::uint8_t>(x ^ y));
  const RgbImage back = decode_png(encode_png(im), "im.png");
  EXPECT_EQ(back.width, 37);
  EXPECT_EQ(back.height, 21);
  EXPECT_EQ(back.pixels, im.pixels);
}

TEST(Png, DamagedFilesAreRefusedByName) {
  const std::string good = encode_png(RgbImage(16, 16, 100));
  for (const std::string& bad :
       {std::string("hello"), good.substr(0, good.size() / 2), good.substr(0, 40)}) {
    try {
      decode_png(bad, "shot.png");
      FAIL() << "accepted " << bad.size() << " bytes";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("shot.png"), std::string::npos) << e.what();
    }
  }
}
