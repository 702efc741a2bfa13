// OutputFile: every output path (files, symlinks, FIFOs, descriptors) and
// the promise that a target is replaced whole or not at all.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

#include "tcal/atomic_file.hpp"
#include "tcal/error.hpp"

namespace fs = std::filesystem;
using tcal::write_file_atomically;

namespace {

class AtomicFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string t = (fs::temp_directory_path() / "tcal-atomic-XXXXXX").string();
    ASSERT_NE(::mkdtemp(t.data()), nullptr);
    dir_ = t;
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  static std::string slurp(const std::string& p) {
    std::ifstream in(p, std::ios::binary);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
  }
  static void put(const std::string& p, const std::string& text) { std::ofstream(p) << text; }
  /// The names in the folder, to see that no temporary is left.
  std::vector<std::string> names() const {
    std::vector<std::string> v;
    for (const auto& e : fs::directory_iterator(dir_)) v.push_back(e.path().filename().string());
    std::sort(v.begin(), v.end());
    return v;
  }
  static mode_t mode_of(const std::string& p) {
    struct stat st {};
    EXPECT_EQ(::stat(p.c_str(), &st), 0);
    return st.st_mode & 07777;
  }
  fs::path dir_;
};

TEST_F(AtomicFileTest, ReplacesAndKeepsTheMode) {
  const std::string p = path("out.json");
  put(p, "old");
  ASSERT_EQ(::chmod(p.c_str(), 0600), 0);
  write_file_atomically(p, "new\n");
  EXPECT_EQ(slurp(p), "new\n");
  EXPECT_EQ(mode_of(p), 0600u);
  ASSERT_EQ(::chmod(p.c_str(), 0751), 0);
  write_file_atomically(p, "newer\n");
  EXPECT_EQ(mode_of(p), 0751u);
  EXPECT_EQ(names(), std::vector<std::string>{"out.json"});
}

TEST_F(AtomicFileTest, NewFileGetsTheUmaskMode) {
  const mode_t old = ::umask(027);
  write_file_atomically(path("a"), "x");
  ::umask(0);
  write_file_atomically(path("b"), "x");
  ::umask(old);
  EXPECT_EQ(mode_of(path("a")), 0640u);  // 0666 & ~027, not mkstemp's 0600
  EXPECT_EQ(mode_of(path("b")), 0666u);
}

TEST_F(AtomicFileTest, FollowsSymlinksToTheirTarget) {
  fs::create_directory(dir_ / "sub");
  put(path("sub/target"), "old");
  ASSERT_EQ(::chmod(path("sub/target").c_str(), 0640), 0);
  fs::create_symlink("sub/target", dir_ / "link");    // relative
  fs::create_symlink(dir_ / "link", dir_ / "link2");  // a chain, absolute
  write_file_atomically(path("link2"), "via link\n");
  EXPECT_TRUE(fs::is_symlink(dir_ / "link"));
  EXPECT_TRUE(fs::is_symlink(dir_ / "link2"));
  EXPECT_EQ(slurp(path("sub/target")), "via link\n");
  EXPECT_EQ(mode_of(path("sub/target")), 0640u);
  // The temporary went to the target's folder and is gone.
  EXPECT_EQ(names(), (std::vector<std::string>{"link", "link2", "sub"}));
  EXPECT_EQ(std::distance(fs::directory_iterator(dir_ / "sub"), fs::directory_iterator()), 1);

  // A dangling link: its target is created, the link stays.
  fs::create_symlink("sub/new", dir_ / "dangling");
  write_file_atomically(path("dangling"), "created\n");
  EXPECT_TRUE(fs::is_symlink(dir_ / "dangling"));
  EXPECT_EQ(slurp(path("sub/new")), "created\n");

  // A loop is an input error, not a hang.
  fs::create_symlink("loop2", dir_ / "loop1");
  fs::create_symlink("loop1", dir_ / "loop2");
  EXPECT_THROW(write_file_atomically(path("loop1"), "x"), tcal::InputError);
}

TEST_F(AtomicFileTest, PlantedSymlinksCannotRedirectTheOutput) {
  // The former scheme wrote PATH.tmp-PID-N without O_EXCL: symlinks planted
  // under those names made tcal overwrite their targets. mkstemp's names are
  // random and opened O_EXCL, so nothing planted is followed.
  put(path("victim"), "victim");
  for (int n = 0; n < 16; ++n)
    fs::create_symlink(dir_ / "victim",
                       dir_ / ("out.tmp-" + std::to_string(::getpid()) + "-" + std::to_string(n)));
  for (int k = 0; k < 16; ++k) write_file_atomically(path("out"), "output\n");
  EXPECT_EQ(slurp(path("victim")), "victim");
  EXPECT_EQ(slurp(path("out")), "output\n");
  EXPECT_EQ(names().size(), 2u + 16u);
}

TEST_F(AtomicFileTest, LongestLegalNameWorks) {
  for (const std::size_t n : {254u, 255u}) {
    const std::string p = path(std::string(n, 'n'));
    write_file_atomically(p, "long\n");
    EXPECT_EQ(slurp(p), "long\n");
    write_file_atomically(p, "again\n");  // replacing it too
    EXPECT_EQ(slurp(p), "again\n");
  }
  EXPECT_EQ(names().size(), 2u);
}

TEST_F(AtomicFileTest, UncommittedLeavesTheOldFileAndNoTemporary) {
  const std::string p = path("keep");
  put(p, "precious");
  try {
    tcal::OutputFile f(p);
    f.stream() << "half a result";
    EXPECT_EQ(names().size(), 2u);  // the temporary exists meanwhile ...
    throw std::runtime_error("failure while writing");
  } catch (const std::runtime_error&) {
  }
  EXPECT_EQ(slurp(p), "precious");
  EXPECT_EQ(names(), std::vector<std::string>{"keep"});  // ... and is gone
}

TEST_F(AtomicFileTest, DirectoryAndMissingFolderAreInputErrors) {
  EXPECT_THROW(tcal::OutputFile f(dir_.string()), tcal::InputError);
  EXPECT_THROW(tcal::OutputFile f(path("no/such/folder/x")), tcal::InputError);
  try {
    tcal::OutputFile f(dir_.string());
  } catch (const tcal::InputError& e) {
    EXPECT_NE(std::string(e.what()).find("is a directory"), std::string::npos) << e.what();
  }
}

TEST_F(AtomicFileTest, FifoIsWrittenNotReplaced) {
  const std::string p = path("fifo");
  ASSERT_EQ(::mkfifo(p.c_str(), 0600), 0);
  std::string got;
  std::thread reader([&] { got = slurp(p); });
  write_file_atomically(p, "through the pipe\n");
  reader.join();
  EXPECT_EQ(got, "through the pipe\n");
  struct stat st {};
  ASSERT_EQ(::lstat(p.c_str(), &st), 0);
  EXPECT_TRUE(S_ISFIFO(st.st_mode));
  EXPECT_EQ(names(), std::vector<std::string>{"fifo"});
}

TEST_F(AtomicFileTest, DescriptorPathsWriteTheOpenDescriptor) {
  int fds[2];
  ASSERT_EQ(::pipe(fds), 0);
  write_file_atomically("/dev/fd/" + std::to_string(fds[1]), "fd ");
  write_file_atomically("/proc/self/fd/" + std::to_string(fds[1]), "proc");
  ::close(fds[1]);
  char buf[64] = {};
  EXPECT_EQ(::read(fds[0], buf, sizeof buf), 7);
  ::close(fds[0]);
  EXPECT_STREQ(buf, "fd proc");
  EXPECT_THROW(write_file_atomically("/dev/fd/999", "x"), tcal::InputError);
}

// Run `body` in a child process; returns its wait status.
template <class F>
int in_child(F body) {
  std::cout.flush();
  const pid_t pid = ::fork();
  if (pid == 0) {
    int rc = 3;
    try {
      rc = body();
    } catch (...) {
      rc = 4;
    }
    ::_exit(rc);
  }
  int status = 0;
  ::waitpid(pid, &status, 0);
  return status;
}

TEST_F(AtomicFileTest, FailedWriteThrowsAndCommitAllKeepsEveryOldFile) {
  put(path("a"), "old a");
  put(path("b"), "old b");
  // A file size limit makes the second file's write fail (EFBIG), like a
  // full disk would, after the first file was written successfully.
  const int status = in_child([&] {
    ::signal(SIGXFSZ, SIG_IGN);
    const rlimit lim{100, 100};
    ::setrlimit(RLIMIT_FSIZE, &lim);
    tcal::OutputFile a(path("a")), b(path("b"));
    a.stream() << "new a";
    b.stream() << std::string(5000, 'b');
    try {
      tcal::commit_all({&a, &b});
    } catch (const tcal::Error& e) {
      return std::string(e.what()).find("write failed") != std::string::npos ? 0 : 5;
    }
    return 6;
  });
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0);
  EXPECT_EQ(slurp(path("a")), "old a");
  EXPECT_EQ(slurp(path("b")), "old b");
  EXPECT_EQ(names(), (std::vector<std::string>{"a", "b"}));
}

TEST_F(AtomicFileTest, SignalRemovesTheTemporaries) {
  put(path("big"), "old");
  for (const int sig : {SIGINT, SIGTERM, SIGHUP}) {
    const int status = in_child([&] {
      tcal::OutputFile f(path("big")), g(path("new"));
      f.stream() << std::string(1 << 20, 'x');
      f.stream().flush();
      ::raise(sig);
      return 7;
    });
    ASSERT_TRUE(WIFSIGNALED(status)) << sig;  // the default action still ends it
    EXPECT_EQ(WTERMSIG(status), sig);
    EXPECT_EQ(names(), std::vector<std::string>{"big"}) << sig;
    EXPECT_EQ(slurp(path("big")), "old");
  }
}

}  // namespace
