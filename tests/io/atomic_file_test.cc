// The one atomic writer: files and folders appear whole or not at all.
#include "quadsmc/io/atomic_file.h"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>

#include <gtest/gtest.h>

#include "quadsmc/io/input_error.h"
#include "tests/common/file_contents.h"
#include "tests/common/temp_root.h"

namespace quadsmc::io {
namespace {

namespace fs = std::filesystem;

fs::path FreshDir(const std::string& name) {
  return test::FreshTempDir("atomic_" + name);  // removed when the test program ends
}

int Entries(const fs::path& d) {
  int n = 0;
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(d)) ++n;
  return n;
}

TEST(AtomicFile, ReplacesAndLeavesNoTemporary) {
  const fs::path d = FreshDir("file");
  WriteFileAtomic((d / "c.yaml").string(), "first\n");
  WriteFileAtomic((d / "c.yaml").string(), "second\n");
  EXPECT_EQ(test::FileBytes(d / "c.yaml"), "second\n");
  EXPECT_EQ(Entries(d), 1);
  // Missing parent folders are created, as for every command's --out.
  WriteFileAtomic((d / "a" / "b" / "c.txt").string(), "x");
  EXPECT_EQ(test::FileBytes(d / "a" / "b" / "c.txt"), "x");
}

TEST(AtomicFile, AFolderInTheWayIsBadInputAndNothingIsWritten) {
  const fs::path d = FreshDir("folder_in_way");
  fs::create_directories(d / "taken");
  EXPECT_THROW(WriteFilesAtomic({{(d / "first.md").string(), "r"}, {(d / "taken").string(), "y"}}), InputError);
  EXPECT_FALSE(fs::exists(d / "first.md"));
  EXPECT_EQ(Entries(d), 1);
}

TEST(AtomicFile, StagedFolderAppearsOnlyOnCommitAndReplacesTheOldOneWhole) {
  const fs::path d = FreshDir("staged");
  const fs::path target = d / "out";
  {
    StagedFolder s(target.string());
    WriteFileAtomic(s.File("a.txt"), "1");
    EXPECT_FALSE(fs::exists(target));
    s.Commit();
  }
  EXPECT_EQ(test::FileBytes(target / "a.txt"), "1");
  {
    StagedFolder s(target.string() + "/");  // a trailing slash names the same folder
    WriteFileAtomic(s.File("b.txt"), "2");
    EXPECT_EQ(test::FileBytes(target / "a.txt"), "1");  // the old folder is intact until Commit
    s.Commit();
  }
  EXPECT_FALSE(fs::exists(target / "a.txt"));  // replaced whole, not merged
  EXPECT_EQ(test::FileBytes(target / "b.txt"), "2");
  {
    StagedFolder s(target.string());
    WriteFileAtomic(s.File("c.txt"), "3");
    // Destroyed without Commit (an exception in the command): target untouched.
  }
  EXPECT_EQ(test::FileBytes(target / "b.txt"), "2");
  EXPECT_EQ(Entries(d), 1);  // no staging or old folder left behind
}

TEST(AtomicFile, StaleStagingOfAKilledProcessIsRemoved) {
  const fs::path d = FreshDir("stale");
  // PID 2^22 + 1 is above Linux's pid_max limit (2^22): no such process runs.
  const fs::path stale = d / ".out.staging-4194305";
  fs::create_directories(stale);
  const fs::path live = d / (".out.staging-" + std::to_string(::getppid()));  // a running process: kept
  fs::create_directories(live);
  StagedFolder s((d / "out").string());
  EXPECT_FALSE(fs::exists(stale));
  EXPECT_TRUE(fs::exists(live));
}

TEST(AtomicFile, AFileInPlaceOfTheTargetFolderIsBadInput) {
  const fs::path d = FreshDir("file_target");
  std::ofstream(d / "out") << "x";
  EXPECT_THROW(StagedFolder((d / "out").string()), InputError);
  EXPECT_EQ(Entries(d), 1);
}

TEST(AtomicFile, WriteFolderAtomic) {
  const fs::path d = FreshDir("folder");
  WriteFolderAtomic((d / "fw").string(), {{"a.h", "A"}, {"b.c", "B"}});
  EXPECT_EQ(test::FileBytes(d / "fw" / "a.h"), "A");
  EXPECT_EQ(test::FileBytes(d / "fw" / "b.c"), "B");
  EXPECT_EQ(Entries(d), 1);
}

TEST(AtomicFile, StreamedFileHoldsAtMostItsBufferAndWritesEveryByte) {
  // GIVEN 10,000 rows of 100 bytes (15 times the buffer), appended one at a time
  const fs::path d = FreshDir("streamed");
  const std::string row = std::string(99, 'x') + "\n";
  std::string expected;
  StreamedFile f((d / "big.csv").string());
  std::size_t max_buffered = 0;
  for (int i = 0; i < 10000; ++i) {
    f.Append(row);
    expected += row;
    max_buffered = std::max(max_buffered, f.buffered_bytes());
  }
  f.Close();
  // THEN the buffer never held more than its size (it drains once full), and the file has every byte
  EXPECT_LT(max_buffered, StreamedFile::kBufferBytes);
  EXPECT_EQ(test::FileBytes(d / "big.csv"), expected);
}

TEST(AtomicFile, StreamedFileInAMissingFolderThrowsNamingThePath) {
  const fs::path p = FreshDir("streamed_missing") / "no" / "such" / "f.csv";
  try {
    StreamedFile f(p.string());
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find(p.string()), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace quadsmc::io
