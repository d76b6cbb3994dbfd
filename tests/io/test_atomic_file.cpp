// AtomicOutput on what users point outputs at: a regular file is replaced atomically; a symlink's
// target is replaced and the link kept; a dangling symlink is refused; /dev/null, a FIFO and
// /dev/stdout are written through and stay what they are (as root, renaming onto /dev/stdout
// replaced the device link with a regular file).
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <thread>

#include "format_test_util.hpp"
#include "gx/atomic_file.hpp"
#include "gx/errors.hpp"

namespace {

using gx::test::read_text;
using gx::test::ScratchDir;
namespace fs = std::filesystem;

TEST(AtomicOutput, SymlinkTargetReplacedLinkKept) {
  ScratchDir dir;
  const std::string target = dir.write("target.json", "old\n");
  fs::create_symlink(target, dir.file("link.json"));
  gx::write_whole_file(dir.file("link.json"), "new\n");
  EXPECT_TRUE(fs::is_symlink(dir.file("link.json")));
  EXPECT_EQ(read_text(target), "new\n");
  EXPECT_EQ(dir.entries(), 2u);  // no temporary left
}

TEST(AtomicOutput, DanglingSymlinkRefused) {
  ScratchDir dir;
  fs::create_symlink(dir.file("missing.json"), dir.file("dangling.json"));
  EXPECT_THROW(gx::write_whole_file(dir.file("dangling.json"), "x"), gx::UsageError);
  EXPECT_TRUE(fs::is_symlink(dir.file("dangling.json")));
  EXPECT_FALSE(fs::exists(dir.file("missing.json")));
}

TEST(AtomicOutput, SpecialFilesWrittenThrough) {
  ScratchDir dir;
  gx::write_whole_file("/dev/null", "nothing\n");
  struct stat st;
  ASSERT_EQ(::stat("/dev/null", &st), 0);
  EXPECT_TRUE(S_ISCHR(st.st_mode));
  const std::string fifo = dir.file("pipe");
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  std::string got;
  std::thread reader([&] { got = read_text(fifo); });
  gx::write_whole_file(fifo, "through the pipe\n");
  reader.join();
  EXPECT_EQ(got, "through the pipe\n");
  ASSERT_EQ(::lstat(fifo.c_str(), &st), 0);
  EXPECT_TRUE(S_ISFIFO(st.st_mode));
  gx::AtomicOutput out("/dev/stdout");
  EXPECT_TRUE(out.direct());
  EXPECT_EQ(out.temp_path(), "/dev/stdout");
  EXPECT_THROW(out.require_regular_file("HDF5"), gx::UsageError);
  out.commit();
  EXPECT_TRUE(fs::is_symlink("/dev/stdout") || fs::is_character_file("/dev/stdout"));
}

TEST(AtomicOutput, RegularFileReplacedWhole) {
  ScratchDir dir;
  const std::string p = dir.write("a.json", "old\n");
  {
    gx::AtomicOutput out(p);
    EXPECT_FALSE(out.direct());
    std::ofstream(out.temp_path()) << "half";
  }  // no commit: the old file stays
  EXPECT_EQ(read_text(p), "old\n");
  EXPECT_EQ(dir.entries(), 1u);
}

}  // namespace
