// SHA-256 (FIPS 180-4), implemented here so that provenance checksums need no crypto library.
#pragma once
#include <array>
#include <cstddef>
#include <cstdint>
#include <string>

namespace gx {

class Sha256 {
 public:
  Sha256();
  void update(const void* data, std::size_t size);
  // Finishes the hash; the object must not be updated afterwards.
  std::array<uint8_t, 32> digest();
  std::string hex_digest();

 private:
  void block(const uint8_t* p);
  std::array<uint32_t, 8> h_;
  std::array<uint8_t, 64> buf_{};
  std::size_t buf_len_ = 0;
  uint64_t total_bytes_ = 0;
};

// Hex SHA-256 of a byte string.
std::string sha256_hex(const std::string& bytes);
// Hex SHA-256 of a file's contents (declared also in formats.hpp); throws InputError if unreadable.
std::string sha256_file(const std::string& path);

}  // namespace gx
