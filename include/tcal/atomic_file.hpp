#pragma once
/// @file atomic_file.hpp
/// Output that appears whole or not at all: written to a temporary file in
/// the target's folder and renamed over it on commit(); an uncommitted file
/// (error, exception) is removed, and an existing file at the path is left
/// as it was. A path that is a device or a pipe (/dev/null, a FIFO) is
/// written directly, since a rename would replace the device node.

#include <fstream>
#include <memory>
#include <optional>
#include <ostream>
#include <string>

namespace tcal {

class AtomicOutputFile {
 public:
  /// Throws tcal::InputError when the temporary file cannot be created.
  explicit AtomicOutputFile(std::string path);
  ~AtomicOutputFile();
  AtomicOutputFile(const AtomicOutputFile&) = delete;
  AtomicOutputFile& operator=(const AtomicOutputFile&) = delete;

  std::ostream& stream() { return out_; }
  /// Flushes, checks for write errors and renames into place.
  void commit();

 private:
  std::string path_, tmp_;
  std::ofstream out_;
  bool committed_ = false;
  bool direct_ = false;  ///< writing to a device or pipe in place
};

/// Standard output, or an AtomicOutputFile when a path is given.
class Output {
 public:
  explicit Output(const std::optional<std::string>& path);
  std::ostream& stream();
  void commit();

 private:
  std::unique_ptr<AtomicOutputFile> file_;
};

/// Writes `text` to `path` atomically.
void write_file_atomically(const std::string& path, const std::string& text);

}  // namespace tcal
