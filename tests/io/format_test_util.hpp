// Helpers of the gx::io format tests: a scratch folder per test, small file writers, and a check
// that a call throws gx::InputError naming the file and the problem.
#pragma once
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <string>

#include "gx/errors.hpp"

namespace gx::test {

class ScratchDir {
 public:
  ScratchDir() {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    std::string name = std::string(info ? info->test_suite_name() : "t") + "_" + (info ? info->name() : "x");
    for (char& c : name)
      if (c == '/') c = '_';
    path_ = std::filesystem::temp_directory_path() / ("gx_io_test_" + std::to_string(::getpid()) + "_" + name);
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~ScratchDir() { std::filesystem::remove_all(path_); }
  std::string file(const std::string& name) const { return (path_ / name).string(); }
  std::string write(const std::string& name, const std::string& content) const {
    std::string p = file(name);
    std::ofstream(p, std::ios::binary) << content;
    return p;
  }
  const std::filesystem::path& path() const { return path_; }
  // Number of entries in the folder (to check that failed writes leave nothing behind).
  std::size_t entries() const {
    std::size_t n = 0;
    for ([[maybe_unused]] const auto& e : std::filesystem::directory_iterator(path_)) ++n;
    return n;
  }

 private:
  std::filesystem::path path_;
};

// Expects fn() to throw InputError whose what() holds `file` and `problem_part`.
inline void expect_input_error(const std::function<void()>& fn, const std::string& file,
                               const std::string& problem_part) {
  try {
    fn();
    ADD_FAILURE() << "no InputError thrown (expected one naming " << file << " and '" << problem_part << "')";
  } catch (const InputError& e) {
    std::string what = e.what();
    EXPECT_NE(what.find(file), std::string::npos) << "message does not name the file: " << what;
    EXPECT_NE(what.find(problem_part), std::string::npos) << "message lacks '" << problem_part << "': " << what;
    EXPECT_EQ(what.find('\n'), std::string::npos) << "message is not one line: " << what;
  } catch (const std::exception& e) {
    ADD_FAILURE() << "wrong exception type: " << e.what();
  }
}

inline std::string read_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

}  // namespace gx::test
