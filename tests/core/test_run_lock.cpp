// One run per output folder: a second lock on a held folder is refused naming the holder; the lock
// is free again once its holder is gone; a link in the lock file's place is never written through.
#include <gtest/gtest.h>

#include <unistd.h>
#include <filesystem>
#include <fstream>
#include <optional>

#include "nb/base/error.h"
#include "nb/io/run_lock.h"
#include "support/error_message.h"
#include "support/test_data.h"

namespace fs = std::filesystem;

TEST(RunLock, ASecondRunOnTheFolderIsRefusedNamingTheHolder) {
  const std::string dir = nb::test::temp_dir("run_lock");
  std::optional<nb::RunLock> first;
  first.emplace(dir);
  const std::string message = nb::test::error_message([&] { nb::RunLock second(dir); });
  EXPECT_NE(message.find("in use by another run"), std::string::npos) << message;
  EXPECT_NE(message.find("pid " + std::to_string(::getpid())), std::string::npos) << message;
  first.reset();
  EXPECT_NO_THROW(nb::RunLock again(dir));
}

TEST(RunLock, ALinkInTheLockFilesPlaceIsRefused) {
  const std::string dir = nb::test::temp_dir("run_lock_link");
  const std::string target = dir + "/precious.txt";
  std::ofstream(target) << "keep me\n";
  fs::create_symlink(target, dir + "/.lock");
  EXPECT_THROW(nb::RunLock lock(dir), nb::Error);
  std::ifstream in(target);
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "keep me");
}
