#include "tcal/atomic_file.hpp"

#include <fcntl.h>
#include <limits.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <cerrno>
#include <charconv>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iostream>
#include <mutex>
#include <streambuf>

#include "tcal/error.hpp"

namespace tcal {
namespace {

std::string errno_text(int e) {
  return std::strerror(e);
}

// ---------------------------------------------------------------------------
// Temporaries removed on SIGINT/SIGTERM/SIGHUP. The handler may only use
// async-signal-safe calls, so the paths live in a fixed table of C strings
// guarded by lock-free atomics: 0 free, 2 being filled, 1 live.
constexpr int kSlots = 64;
char g_tmp_path[kSlots][PATH_MAX];
std::atomic<int> g_tmp_state[kSlots];
constexpr std::array<int, 3> kSignals = {SIGINT, SIGTERM, SIGHUP};

extern "C" void remove_temporaries_and_reraise(int sig) {
  for (int i = 0; i < kSlots; ++i)
    if (g_tmp_state[i].load() == 1) ::unlink(g_tmp_path[i]);
  ::signal(sig, SIG_DFL);
  ::raise(sig);
}

void install_signal_handlers() {
  static std::once_flag once;
  std::call_once(once, [] {
    for (int sig : kSignals) {
      struct sigaction old {};
      if (::sigaction(sig, nullptr, &old) != 0) continue;
      // An ignored signal (nohup) stays ignored; a handler set by the host
      // program is its business.
      if (old.sa_handler != SIG_DFL) continue;
      struct sigaction sa {};
      sa.sa_handler = remove_temporaries_and_reraise;
      sigemptyset(&sa.sa_mask);
      sa.sa_flags = 0;
      ::sigaction(sig, &sa, nullptr);
    }
  });
}

/// Returns the slot, or -1 when the table is full or the path too long (the
/// temporary is then only removed by the destructor).
int register_temporary(const std::string& path) {
  install_signal_handlers();
  if (path.size() >= PATH_MAX) return -1;
  for (int i = 0; i < kSlots; ++i) {
    int expected = 0;
    if (g_tmp_state[i].compare_exchange_strong(expected, 2)) {
      std::memcpy(g_tmp_path[i], path.c_str(), path.size() + 1);
      g_tmp_state[i].store(1);
      return i;
    }
  }
  return -1;
}

void unregister_temporary(int slot) {
  if (slot >= 0) g_tmp_state[slot].store(0);
}

mode_t current_umask() {
  // /proc/self/status has it without the umask(0) window that another
  // thread creating a file could fall into.
  std::ifstream status("/proc/self/status");
  std::string line;
  while (std::getline(status, line))
    if (line.rfind("Umask:", 0) == 0)
      return static_cast<mode_t>(std::stoul(line.substr(6), nullptr, 8));
  const mode_t m = ::umask(022);
  ::umask(m);
  return m;
}

/// A streambuf over a file descriptor that checks every write(2).
class FdBuf : public std::streambuf {
 public:
  explicit FdBuf(int fd) : fd_(fd) { setp(buf_.data(), buf_.data() + buf_.size()); }
  int error() const { return error_; }
  /// Writes what is buffered; false (and error() set) on failure.
  bool drain() {
    const char* p = pbase();
    std::size_t n = static_cast<std::size_t>(pptr() - pbase());
    while (n > 0 && error_ == 0) {
      const ssize_t w = ::write(fd_, p, n);
      if (w < 0) {
        if (errno == EINTR) continue;
        error_ = errno;
      } else if (w == 0) {
        error_ = EIO;
      } else {
        p += w;
        n -= static_cast<std::size_t>(w);
      }
    }
    setp(buf_.data(), buf_.data() + buf_.size());
    return error_ == 0;
  }

 protected:
  int_type overflow(int_type c) override {
    if (!drain()) return traits_type::eof();
    if (!traits_type::eq_int_type(c, traits_type::eof())) {
      *pptr() = traits_type::to_char_type(c);
      pbump(1);
    }
    return traits_type::not_eof(c);
  }
  int sync() override { return drain() ? 0 : -1; }

 private:
  int fd_;
  int error_ = 0;
  std::array<char, 1 << 16> buf_;
};

/// The descriptor N named by /dev/stdout, /dev/stderr, /dev/fd/N or
/// /proc/self/fd/N (or /proc/PID/fd/N of this process); -1 otherwise.
int descriptor_alias(const std::string& p) {
  if (p == "/dev/stdout") return 1;
  if (p == "/dev/stderr") return 2;
  std::string rest;
  const std::string own = "/proc/" + std::to_string(::getpid()) + "/fd/";
  for (const std::string prefix : {"/dev/fd/", "/proc/self/fd/", own.c_str()})
    if (p.rfind(prefix, 0) == 0) rest = p.substr(prefix.size());
  if (rest.empty()) return -1;
  int n = -1;
  const auto [end, ec] = std::from_chars(rest.data(), rest.data() + rest.size(), n);
  return ec == std::errc() && end == rest.data() + rest.size() ? n : -1;
}

std::string folder_of(const std::string& p) {
  const auto slash = p.rfind('/');
  if (slash == std::string::npos) return ".";
  if (slash == 0) return "/";
  return p.substr(0, slash);
}

}  // namespace

struct OutputFile::Impl {
  enum class Kind { kStdout, kDirect, kReplace } kind = Kind::kStdout;
  std::string target;  // the final path (symlinks followed)
  std::string tmp;     // kReplace: the temporary
  int fd = -1;
  int slot = -1;
  bool prepared = false, published = false;
  std::unique_ptr<FdBuf> buf;
  std::unique_ptr<std::ostream> os;

  void open_stream() {
    buf = std::make_unique<FdBuf>(fd);
    os = std::make_unique<std::ostream>(buf.get());
  }
};

OutputFile::OutputFile(const std::string& path) : path_(path), impl_(std::make_unique<Impl>()) {
  Impl& m = *impl_;
  if (path == "-") return;  // standard output
  if (path.empty()) throw InputError(path, 0, 0, "empty output path");
  std::string p = path;
  struct stat st {};
  bool exists = false;
  for (int hops = 0;; ++hops) {
    if (hops > 40) throw InputError(path, 0, 0, "too many levels of symbolic links");
    if (const int n = descriptor_alias(p); n >= 0) {
      m.kind = Impl::Kind::kDirect;
      m.target = p;
      m.fd = ::fcntl(n, F_DUPFD_CLOEXEC, 3);
      if (m.fd < 0)
        throw InputError(path, 0, 0, "descriptor " + std::to_string(n) + " is not open");
      m.open_stream();
      return;
    }
    if (::lstat(p.c_str(), &st) != 0) {
      if (errno != ENOENT) throw InputError(path, 0, 0, "cannot write: " + errno_text(errno));
      break;
    }
    if (!S_ISLNK(st.st_mode)) {
      exists = true;
      break;
    }
    std::string link(PATH_MAX, '\0');
    const ssize_t n = ::readlink(p.c_str(), link.data(), link.size());
    if (n < 0) throw InputError(path, 0, 0, "cannot read symbolic link: " + errno_text(errno));
    link.resize(static_cast<std::size_t>(n));
    p = (link.front() == '/') ? link : folder_of(p) + "/" + link;
  }
  m.target = p;
  if (exists && S_ISDIR(st.st_mode)) throw InputError(path, 0, 0, "is a directory");
  if (exists && !S_ISREG(st.st_mode)) {
    // A device, FIFO or socket: renaming over it would destroy it.
    m.kind = Impl::Kind::kDirect;
    m.fd = ::open(p.c_str(), O_WRONLY | O_NOCTTY | O_CLOEXEC);
    if (m.fd < 0) throw InputError(path, 0, 0, "cannot open for writing: " + errno_text(errno));
    m.open_stream();
    return;
  }
  m.kind = Impl::Kind::kReplace;
  m.tmp = folder_of(p) + "/.tcal-XXXXXX";
  m.fd = ::mkostemp(m.tmp.data(), O_CLOEXEC);
  if (m.fd < 0) throw InputError(path, 0, 0, "cannot create output file: " + errno_text(errno));
  m.slot = register_temporary(m.tmp);
  const mode_t mode = exists ? (st.st_mode & 07777) : (0666 & ~current_umask());
  if (::fchmod(m.fd, mode) != 0) {
    const int e = errno;
    ::close(m.fd);
    ::unlink(m.tmp.c_str());
    unregister_temporary(m.slot);
    throw InputError(path, 0, 0, "cannot set the mode of the output: " + errno_text(e));
  }
  // Best effort: root replacing another user's file keeps its owner.
  if (exists && ::geteuid() == 0 && (st.st_uid != 0 || st.st_gid != 0))
    if (::fchown(m.fd, st.st_uid, st.st_gid) != 0) {
    }
  m.open_stream();
}

OutputFile::~OutputFile() {
  Impl& m = *impl_;
  if (m.kind == Impl::Kind::kStdout) return;
  if (m.fd >= 0) ::close(m.fd);
  if (m.kind == Impl::Kind::kReplace && !m.published) {
    ::unlink(m.tmp.c_str());
    unregister_temporary(m.slot);
  }
}

std::ostream& OutputFile::stream() {
  return impl_->os ? *impl_->os : std::cout;
}

void OutputFile::prepare() {
  Impl& m = *impl_;
  if (m.prepared) return;
  if (m.kind == Impl::Kind::kStdout) {
    std::cout.flush();
    if (!std::cout || std::fflush(stdout) != 0)
      throw Error("write to standard output failed: " + errno_text(errno));
    m.prepared = true;
    return;
  }
  m.os->flush();
  const auto fail = [&](const std::string& what, int e) {
    throw Error(path_ + ": " + what + ": " + errno_text(e));
  };
  if (!*m.os || m.buf->error() != 0) fail("write failed", m.buf->error() ? m.buf->error() : EIO);
  if (m.kind == Impl::Kind::kReplace && ::fsync(m.fd) != 0) fail("fsync failed", errno);
  const int fd = m.fd;
  m.fd = -1;
  if (::close(fd) != 0 && errno != EINTR) fail("write failed", errno);
  m.prepared = true;
}

void OutputFile::publish() {
  Impl& m = *impl_;
  if (!m.prepared) prepare();
  if (m.kind != Impl::Kind::kReplace || m.published) return;
  if (::rename(m.tmp.c_str(), m.target.c_str()) != 0)
    throw Error(path_ + ": cannot move output into place: " + errno_text(errno));
  m.published = true;
  unregister_temporary(m.slot);
  // The rename itself is durable only once the folder is on disk.
  const int dir = ::open(folder_of(m.target).c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (dir >= 0) {
    ::fsync(dir);
    ::close(dir);
  }
}

void OutputFile::commit() {
  prepare();
  publish();
}

void commit_all(const std::vector<OutputFile*>& files) {
  for (OutputFile* f : files) f->prepare();
  for (OutputFile* f : files) f->publish();
}

Output::Output(const std::optional<std::string>& path) {
  if (path) file_ = std::make_unique<OutputFile>(*path);
}

std::ostream& Output::stream() {
  return file_ ? file_->stream() : std::cout;
}

void Output::commit() {
  if (file_)
    file_->commit();
  else
    flush_standard_output();
}

void write_file_atomically(const std::string& path, const std::string& text) {
  OutputFile f(path);
  f.stream() << text;
  f.commit();
}

void flush_standard_output() {
  std::cout.flush();
  if (!std::cout) throw Error("write to standard output failed");
  if (std::fflush(stdout) != 0 || std::ferror(stdout))
    throw Error("write to standard output failed: " + errno_text(errno));
}

}  // namespace tcal
