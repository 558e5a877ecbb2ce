// Fnv1a64 / HashHex (client/core/src/hash.cpp): the values every recorded checksum relies on.
#include "curb/core/hash.hpp"

#include <gtest/gtest.h>

#include <fstream>
#include <sstream>
#include <string>

namespace curb {
namespace {

TEST(HashTest, KnownValuesAndChunking) {
  EXPECT_EQ(Fnv1a64(""), kFnv1a64Start);
  EXPECT_EQ(HashHex(Fnv1a64("")), "14650fb0739d0383");
  EXPECT_EQ(HashHex(Fnv1a64("a")), "44bd8ad473cd9906");
  EXPECT_EQ(HashHex(Fnv1a64("seed: 1\n")), "75262b5ebc07640f");
  EXPECT_EQ(Fnv1a64("bar", Fnv1a64("foo")), Fnv1a64("foobar"));
  EXPECT_EQ(HashHex(0x236fc4cf60dc043ULL), "0236fc4cf60dc043");
  const std::string bytes("\x00\xff\x80", 3);
  EXPECT_EQ(Fnv1a64(bytes), Fnv1a64(std::string_view("\xff\x80", 2), Fnv1a64(std::string_view("\x00", 1))));
}

// The checksum models/default/model.yaml records for its VAE weights.
TEST(HashTest, MatchesTheShippedModelChecksum) {
  std::ifstream in(std::string(CURB_SOURCE_DIR) + "/models/default/vae.pt", std::ios::binary);
  ASSERT_TRUE(in.good());
  std::ostringstream bytes;
  bytes << in.rdbuf();
  EXPECT_EQ(HashHex(Fnv1a64(bytes.str())), "7236b0f056cc94c6");
}

}  // namespace
}  // namespace curb
