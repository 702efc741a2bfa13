#pragma once
/// @file atomic_file.hpp
/// Every output tcal writes goes through OutputFile, which decides once, from
/// the path, how to write it:
///
/// * "-" is standard output (std::cout, flushed and checked on commit).
/// * A symbolic link is followed to its final target (a dangling link's
///   target is created); what follows applies to that target.
/// * /dev/stdout, /dev/stderr, /dev/fd/N and /proc/self/fd/N are the open
///   descriptor N itself (so `-o /dev/stdout >> log` appends, as the shell
///   meant), and other special files (character and block devices, FIFOs,
///   sockets) are opened and written directly: nothing is renamed over them.
/// * A regular file (or a new one) appears whole or not at all: the data go
///   to a temporary created with mkstemp (O_EXCL: a planted symlink cannot
///   redirect it) in the target's own folder under a short name (so a
///   255-byte file name works), which gets the replaced file's mode and owner
///   (a new file: 0666 & ~umask), is fsynced, renamed over the target, and
///   the folder is fsynced. Until commit() nothing at the path changes; an
///   uncommitted temporary (error, exception) is removed.
///
/// On SIGINT, SIGTERM and SIGHUP the temporaries still open are removed
/// (an async-signal-safe handler over a fixed table of 64 paths, then the
/// default action is re-raised). SIGKILL cannot be caught: a killed run
/// leaves its temporary ".tcal-XXXXXX" in the target's folder, never a
/// damaged target.
///
/// Every write is checked: a failed write, flush, fsync, close or rename
/// throws tcal::Error (exit status 1 at the command line).

#include <memory>
#include <optional>
#include <ostream>
#include <string>
#include <vector>

namespace tcal {

class OutputFile {
 public:
  /// Opens `path` as described above. Throws tcal::InputError when the
  /// output cannot be opened or created (a directory, a missing folder, no
  /// permission).
  explicit OutputFile(const std::string& path);
  ~OutputFile();
  OutputFile(const OutputFile&) = delete;
  OutputFile& operator=(const OutputFile&) = delete;

  std::ostream& stream();
  /// Flushes, checks for write errors and (for a regular file) fsyncs and
  /// renames into place.
  void commit();

  /// The first half of commit(): flushes, checks, fsyncs and closes, but
  /// leaves the target untouched. Throws tcal::Error on a failed write.
  void prepare();
  /// The second half: moves a prepared temporary into place.
  void publish();

  /// The path as given.
  const std::string& path() const { return path_; }

 private:
  struct Impl;
  std::string path_;
  std::unique_ptr<Impl> impl_;
};

/// The former name: every output file is an OutputFile.
using AtomicOutputFile = OutputFile;

/// Commits several files all or nothing: every one is written, checked and
/// fsynced (prepare) before the first is renamed into place (publish), so a
/// failed write leaves every old file as it was.
void commit_all(const std::vector<OutputFile*>& files);

/// Standard output when no path is given, else an OutputFile.
class Output {
 public:
  explicit Output(const std::optional<std::string>& path);
  std::ostream& stream();
  void commit();

 private:
  std::unique_ptr<OutputFile> file_;
};

/// Writes `text` to `path` through OutputFile.
void write_file_atomically(const std::string& path, const std::string& text);

/// Flushes std::cout and C's stdout; throws tcal::Error when anything
/// written to standard output was lost (a closed pipe, a full disk).
void flush_standard_output();

}  // namespace tcal
