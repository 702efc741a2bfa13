#include "tcal/atomic_file.hpp"

#include <unistd.h>

#include <atomic>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <system_error>

#include "tcal/error.hpp"

namespace tcal {

AtomicOutputFile::AtomicOutputFile(std::string path) : path_(std::move(path)) {
  // A device or pipe (/dev/null, /dev/stdout, a FIFO) is written in place:
  // renaming a temporary file over it would replace the device node itself.
  std::error_code ec;
  const auto st = std::filesystem::status(path_, ec);
  if (!ec && std::filesystem::exists(st) && !std::filesystem::is_regular_file(st) &&
      !std::filesystem::is_directory(st)) {
    direct_ = true;
    out_.open(path_, std::ios::binary);
    if (!out_) throw InputError(path_, 0, 0, "cannot open output");
    return;
  }
  static std::atomic<unsigned> counter{0};
  tmp_ = path_ + ".tmp-" + std::to_string(::getpid()) + "-" + std::to_string(counter++);
  out_.open(tmp_, std::ios::binary | std::ios::trunc);
  if (!out_) throw InputError(path_, 0, 0, "cannot create output file");
}

AtomicOutputFile::~AtomicOutputFile() {
  if (!committed_ && !direct_) {
    out_.close();
    std::error_code ec;
    std::filesystem::remove(tmp_, ec);
  }
}

void AtomicOutputFile::commit() {
  out_.flush();
  const bool ok = static_cast<bool>(out_);
  out_.close();
  if (!ok || out_.fail()) throw Error(path_ + ": write failed");
  committed_ = direct_;
  if (direct_) return;
  std::error_code ec;
  std::filesystem::rename(tmp_, path_, ec);
  if (ec) throw Error(path_ + ": cannot move output into place: " + ec.message());
  committed_ = true;
}

Output::Output(const std::optional<std::string>& path) {
  if (path && *path != "-") file_ = std::make_unique<AtomicOutputFile>(*path);
}

std::ostream& Output::stream() {
  return file_ ? file_->stream() : std::cout;
}

void Output::commit() {
  if (file_) {
    file_->commit();
  } else {
    std::cout.flush();
    if (!std::cout) throw Error("write to standard output failed");
  }
}

void write_file_atomically(const std::string& path, const std::string& text) {
  AtomicOutputFile f(path);
  f.stream() << text;
  f.commit();
}

}  // namespace tcal
