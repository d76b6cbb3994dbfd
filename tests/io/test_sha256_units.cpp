// SHA-256 against the FIPS 180-2 / NIST test vectors; units; time stamps.
#include <gtest/gtest.h>

#include <regex>
#include <string>

#include "format_test_util.hpp"
#include "gx/errors.hpp"
#include "gx/formats.hpp"
#include "gx/sha256.hpp"

namespace {

using gx::test::ScratchDir;

// FIPS 180-2 Appendix B vectors (and the NIST empty-string digest).
TEST(Sha256, FipsVectors) {
  EXPECT_EQ(gx::sha256_hex(""), "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
  EXPECT_EQ(gx::sha256_hex("abc"), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  EXPECT_EQ(gx::sha256_hex("abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq"),
            "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
  EXPECT_EQ(gx::sha256_hex(std::string(1000000, 'a')),
            "cdc76e5c9914fb9281a1c7e284d73e67f1809a48a497200e046d39ccc7112cd0");
}

// Incremental updates of every split give the one-shot digest (padding edge cases 55/56/64 bytes).
TEST(Sha256, ChunkedUpdatesMatchOneShot) {
  for (std::size_t len : {0u, 1u, 55u, 56u, 57u, 63u, 64u, 65u, 119u, 120u, 200u}) {
    std::string msg;
    for (std::size_t i = 0; i < len; ++i) msg += static_cast<char>('a' + (i * 7) % 26);
    const std::string ref = gx::sha256_hex(msg);
    for (std::size_t split = 0; split <= len; split += 13) {
      gx::Sha256 h;
      h.update(msg.data(), split);
      h.update(msg.data() + split, len - split);
      EXPECT_EQ(h.hex_digest(), ref) << "len " << len << " split " << split;
    }
  }
}

TEST(Sha256, File) {
  ScratchDir dir;
  auto p = dir.write("abc.txt", "abc");
  EXPECT_EQ(gx::sha256_file(p), "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
  gx::test::expect_input_error([&] { gx::sha256_file(dir.file("missing")); }, dir.file("missing"), "cannot open");
}

TEST(Units, MetresPerUnit) {
  EXPECT_EQ(gx::metres_per_unit("m"), 1.0);
  EXPECT_EQ(gx::metres_per_unit("cm"), 1e-2);
  EXPECT_EQ(gx::metres_per_unit("mm"), 1e-3);
  EXPECT_EQ(gx::metres_per_unit("um"), 1e-6);
  EXPECT_EQ(gx::metres_per_unit("1"), 1.0);
  EXPECT_EQ(gx::metres_per_unit("d"), 1.0);
  EXPECT_THROW(gx::metres_per_unit("inch"), gx::UsageError);
  EXPECT_THROW(gx::metres_per_unit(""), gx::UsageError);
}

TEST(Provenance, UtcNowIso8601) {
  const std::string t = gx::utc_now_iso8601();
  EXPECT_TRUE(std::regex_match(t, std::regex(R"(20[0-9]{2}-[01][0-9]-[0-3][0-9]T[0-2][0-9]:[0-5][0-9]:[0-6][0-9]Z)"))) << t;
}

}  // namespace
