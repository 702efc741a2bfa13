#pragma once
/// @file sha256.hpp
/// SHA-256 (FIPS 180-4) of a byte string, for the provenance of calibration
/// files (which input produced them): OpenSSL's libcrypto (EVP), kept out of
/// this header. Checked against the FIPS test vectors.

#include <cstddef>
#include <istream>
#include <memory>
#include <string>
#include <string_view>

namespace tcal {

/// Incremental SHA-256: update() with the bytes in any pieces, hex() at any
/// time gives the digest of all bytes so far.
class Sha256 {
 public:
  Sha256();
  ~Sha256();
  Sha256(Sha256&&) noexcept;
  Sha256& operator=(Sha256&&) noexcept;
  void update(const void* data, std::size_t n);
  std::string hex() const;

 private:
  struct State;  // libcrypto's digest context (src/sha256.cpp)
  std::unique_ptr<State> state_;
};

/// An input file ("-": standard input) read through a stream that hashes
/// every byte as the reader takes it: the digest is of exactly the bytes
/// parsed, and a FIFO or a process substitution `<(...)`, which can be read
/// once only, works (no second pass over the file).
class HashingInput {
 public:
  /// Throws tcal::InputError when the file cannot be opened.
  explicit HashingInput(const std::string& path);
  ~HashingInput();
  std::istream& stream();
  /// The name for messages: the path, or "<stdin>".
  const std::string& source() const { return source_; }
  /// Digest of the bytes read so far: read to the end first.
  std::string sha256_hex() const;

 private:
  struct Impl;
  std::string source_;
  std::unique_ptr<Impl> impl_;
};

/// Lower-case hexadecimal SHA-256 digest of `data`.
std::string sha256_hex(std::string_view data);
/// Digest of a file's bytes; throws tcal::InputError when it cannot be read.
std::string sha256_file_hex(const std::string& path);

}  // namespace tcal
