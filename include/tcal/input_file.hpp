#pragma once
/// @file input_file.hpp
/// Opening the files tcal reads, with errors that name the file: below every
/// reader (JSON, CSV, the logs, the hashing input of sha256.hpp), which use
/// it and nothing else of each other.

#include <fstream>
#include <string>

namespace tcal {

/// Opens a file for reading in binary mode; throws tcal::InputError "PATH:
/// is a directory" or "PATH: cannot open file: REASON".
std::ifstream open_input_file(const std::string& path);

/// Reads the whole file; throws tcal::InputError when it cannot be opened.
std::string read_text_file(const std::string& path);

}  // namespace tcal
