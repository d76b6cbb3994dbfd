// Global heap collection layout (HDF5 File Format Specification 3.0, section III.E):
//   "GCOL" | version 1 | 3 reserved | collection size (L bytes, includes this header)
//   objects: index (2) | reference count (2) | reserved (4) | size (L) | data padded to 8
//   index 0 is the free space; its size counts its own header.
// L (size of lengths) comes from the superblock.
#include "gx/h5_heap_check.hpp"

#include <sys/stat.h>

#include <algorithm>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <mutex>
#include <set>
#include <tuple>
#include <vector>

#include "gx/errors.hpp"

namespace gx {
namespace {

constexpr char kHdf5Signature[] = "\x89HDF\r\n\x1a\n";
constexpr std::size_t kChunk = std::size_t(1) << 22;  // bytes scanned per read

uint64_t read_le(const uint8_t* p, unsigned n) {
  uint64_t v = 0;
  for (unsigned i = 0; i < n; ++i) v |= uint64_t(p[i]) << (8 * i);
  return v;
}

class HeapScanner {
 public:
  HeapScanner(const std::string& path, uint64_t file_size) : path_(path), size_(file_size), in_(path, std::ios::binary) {
    if (!in_) throw InputError(path, "cannot read");
  }

  void run() {
    read_length_size();
    std::vector<uint8_t> buf;
    for (uint64_t at = 0; at < size_; at += kChunk) {
      // Overlap by a header so that a signature across two reads is seen once, in the first.
      const uint64_t n = std::min<uint64_t>(kChunk + 3, size_ - at);
      read(at, n, buf);
      for (uint64_t i = 0; i + 4 <= n && i < kChunk; ++i)
        if (buf[i] == 'G' && std::memcmp(&buf[i], "GCOL", 4) == 0) check_collection(at + i);
    }
  }

 private:
  void read(uint64_t at, uint64_t n, std::vector<uint8_t>& buf) {
    buf.resize(n);
    in_.clear();
    in_.seekg(static_cast<std::streamoff>(at));
    in_.read(reinterpret_cast<char*>(buf.data()), static_cast<std::streamsize>(n));
    if (static_cast<uint64_t>(in_.gcount()) != n) throw InputError(path_, "cannot read (short read)");
  }

  [[noreturn]] void damaged(uint64_t at, const std::string& what) const {
    throw InputError(path_, "global heap at byte " + std::to_string(at) + ": " + what + " (damaged file)");
  }

  // The superblock sits at byte 0, 512, 1024, 2048 ... (after a user block).
  void read_length_size() {
    std::vector<uint8_t> b;
    for (uint64_t at = 0; at + 16 <= size_; at = at == 0 ? 512 : at * 2) {
      read(at, 16, b);
      if (std::memcmp(b.data(), kHdf5Signature, 8) != 0) continue;
      const unsigned version = b[8];
      const unsigned l = version < 2 ? b[14] : b[10];
      if (l == 2 || l == 4 || l == 8) length_size_ = l;
      return;
    }
  }

  void check_collection(uint64_t at) {
    const uint64_t header = 8 + length_size_;
    if (at + header > size_) return;  // too short to be a collection libhdf5 would load
    std::vector<uint8_t> h;
    read(at, header, h);
    if (h[4] != 1) return;  // libhdf5 refuses other versions itself
    const uint64_t csize = read_le(&h[8], length_size_);
    if (csize < header || csize > size_ - at)
      damaged(at, "collection size " + std::to_string(csize) + " exceeds the file");
    std::vector<uint8_t> c;
    read(at, csize, c);
    check_objects(at, c);
  }

  // Walks the object table as libhdf5's parser does, with every step bounded.
  void check_objects(uint64_t at, const std::vector<uint8_t>& c) const {
    const uint64_t objhdr = 8 + length_size_;
    uint64_t p = 8 + length_size_;
    while (p < c.size()) {
      if (p + objhdr > c.size()) break;  // a tail too small for an object is free space
      const unsigned idx = static_cast<unsigned>(read_le(&c[p], 2));
      const uint64_t osize = read_le(&c[p + 8], length_size_);
      const uint64_t room = c.size() - p;
      uint64_t need = osize;
      if (idx > 0) {
        if (osize > room) damaged(at, "object " + std::to_string(idx) + " of " + std::to_string(osize) + " bytes exceeds its collection");
        need = objhdr + (osize + 7) / 8 * 8;
      } else if (osize < objhdr) {
        damaged(at, "free-space object of " + std::to_string(osize) + " bytes");
      }
      if (need > room) damaged(at, "object " + std::to_string(idx) + " exceeds its collection");
      p += need;
    }
  }

  std::string path_;
  uint64_t size_;
  std::ifstream in_;
  unsigned length_size_ = 8;
};

}  // namespace

void check_global_heaps(const std::string& path) {
  static std::mutex mutex;
  static std::set<std::tuple<std::string, uint64_t, int64_t, int64_t>> checked;
  struct stat st {};
  if (::stat(path.c_str(), &st) != 0) throw InputError(path, "cannot open");
  const auto key = std::make_tuple(path, static_cast<uint64_t>(st.st_size), static_cast<int64_t>(st.st_mtim.tv_sec),
                                   static_cast<int64_t>(st.st_mtim.tv_nsec));
  std::lock_guard<std::mutex> lock(mutex);
  if (checked.count(key)) return;
  HeapScanner(path, static_cast<uint64_t>(st.st_size)).run();
  checked.insert(key);
}

}  // namespace gx
