#pragma once
/// @file sha256.hpp
/// SHA-256 (FIPS 180-4) of a byte string, for the provenance of calibration
/// files (which input produced them). Checked against the FIPS test vectors.

#include <string>
#include <string_view>

namespace tcal {

/// Lower-case hexadecimal SHA-256 digest of `data`.
std::string sha256_hex(std::string_view data);
/// Digest of a file's bytes; throws tcal::InputError when it cannot be read.
std::string sha256_file_hex(const std::string& path);

}  // namespace tcal
