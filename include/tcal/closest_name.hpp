#pragma once
/// @file closest_name.hpp
/// "Did you mean …?": the one edit-distance helper behind every suggestion
/// tcal makes for a misspelt name (JSON keys, CSV columns, mount terms,
/// verbs).

#include <initializer_list>
#include <string>
#include <string_view>
#include <vector>

namespace tcal {

/// The closest of `known` to `word` (Levenshtein distance; a word that
/// begins exactly one known name, "heading" of "heading_deg", counts as one
/// edit), when close enough to be a likely misspelling: at
/// most max(2, |word|/3) edits. Empty otherwise.
std::string closest_key(std::string_view word, std::initializer_list<std::string_view> known);
std::string closest_key(std::string_view word, const std::vector<std::string>& known);

}  // namespace tcal
