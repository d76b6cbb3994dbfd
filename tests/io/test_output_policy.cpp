// The output-path policy (gx/output_policy.hpp): an output is never an input under another name
// (./, a symlink, a hard link), a replaced folder never holds an input, two outputs are never one
// file. Oracle: the file system's own device + inode.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "format_test_util.hpp"
#include "gx/errors.hpp"
#include "gx/output_policy.hpp"

namespace {

using gx::test::ScratchDir;
namespace fs = std::filesystem;

void touch(const std::string& p) { std::ofstream(p) << "x\n"; }

TEST(OutputPolicy, OutputIsInputUnderAnyName) {
  ScratchDir dir;
  const std::string in = dir.file("p.csv");
  touch(in);
  const fs::path d = fs::path(in).parent_path();
  fs::create_symlink(in, dir.file("link.csv"));
  ASSERT_EQ(::link(in.c_str(), dir.file("hard.csv").c_str()), 0);
  for (const std::string& out : {in, (d / "." / "p.csv").string(), dir.file("link.csv"), dir.file("hard.csv")})
    EXPECT_THROW(gx::check_outputs({{in}, {out}, {}}), gx::UsageError) << out;
  EXPECT_NO_THROW(gx::check_outputs({{in}, {dir.file("new.csv"), "", "-"}, {}}));
  EXPECT_TRUE(gx::same_file(in, dir.file("hard.csv")));
  EXPECT_FALSE(gx::same_file(in, dir.file("new.csv")));
}

TEST(OutputPolicy, TwoOutputsOneFile) {
  ScratchDir dir;
  EXPECT_THROW(gx::check_outputs({{}, {dir.file("a.json"), dir.file("./a.json")}, {}}), gx::UsageError);
  EXPECT_NO_THROW(gx::check_outputs({{}, {dir.file("a.json"), dir.file("b.json")}, {}}));
}

TEST(OutputPolicy, ReplacedFolderNeverHoldsAnInput) {
  ScratchDir dir;
  const fs::path out = fs::path(dir.file("out"));
  fs::create_directories(out / "sub");
  touch((out / "sub" / "exp.h5").string());
  EXPECT_THROW(gx::check_outputs({{(out / "sub" / "exp.h5").string()}, {}, {out.string()}}), gx::UsageError);
  // The folder holding the inputs, named relatively: the case that deleted users' data.
  const fs::path cwd = fs::current_path();
  fs::current_path(out / "sub");
  EXPECT_THROW(gx::check_outputs({{"exp.h5"}, {}, {"."}}), gx::UsageError);
  EXPECT_THROW(gx::check_outputs({{"exp.h5"}, {}, {"../sub"}}), gx::UsageError);
  fs::current_path(cwd);
  EXPECT_NO_THROW(gx::check_outputs({{(out / "sub" / "exp.h5").string()}, {}, {dir.file("other")}}));
  EXPECT_THROW(gx::check_outputs({{}, {(out / "report.json").string()}, {out.string()}}), gx::UsageError);
}

}  // namespace
