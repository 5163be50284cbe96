#pragma once
// A fresh directory under /tmp for the files of one test, removed with its files at the end (the
// serial shape and bed tests; the MPI tests use test_util.hpp's test_out/ folders instead).
#include <gtest/gtest.h>
#include <stdlib.h>

#include <filesystem>
#include <string>
#include <system_error>
#include <vector>

namespace dem::test {

struct TmpDir {
  std::string path;
  explicit TmpDir(const std::string& name) {
    std::string tmpl = "/tmp/dem_" + name + "_XXXXXX";
    std::vector<char> buf(tmpl.begin(), tmpl.end());
    buf.push_back('\0');
    const char* d = mkdtemp(buf.data());
    EXPECT_NE(d, nullptr) << "mkdtemp " << tmpl;
    path = d ? std::string(d) : std::string("/tmp");
  }
  ~TmpDir() {
    if (path != "/tmp") {
      std::error_code ec;
      std::filesystem::remove_all(path, ec);
    }
  }
  TmpDir(const TmpDir&) = delete;
  TmpDir& operator=(const TmpDir&) = delete;
};

}  // namespace dem::test
