#include "tcal/closest_name.hpp"

#include <algorithm>
#include <cstddef>

namespace tcal {

std::string closest_key(std::string_view word, std::initializer_list<std::string_view> known) {
  return closest_key(word, std::vector<std::string>(known.begin(), known.end()));
}

std::string closest_key(std::string_view word, const std::vector<std::string>& known) {
  // A name written without its unit suffix ("heading" for "heading_deg")
  // is one edit from it, when it begins only one of the names: "target"
  // begins target_az_deg, target_el_deg and more, and says none of them.
  const bool prefix_unique =
      word.size() >= 3 &&
      std::count_if(known.begin(), known.end(), [&](const std::string& k) {
        return k.size() > word.size() && std::string_view(k).substr(0, word.size()) == word;
      }) == 1;
  std::string best;
  std::size_t best_d = std::string::npos;
  for (const std::string_view k : known) {
    // Levenshtein distance, one row.
    std::vector<std::size_t> row(k.size() + 1);
    for (std::size_t j = 0; j <= k.size(); ++j) row[j] = j;
    for (std::size_t i = 1; i <= word.size(); ++i) {
      std::size_t diag = row[0];
      row[0] = i;
      for (std::size_t j = 1; j <= k.size(); ++j) {
        const std::size_t up = row[j];
        row[j] = std::min({row[j] + 1, row[j - 1] + 1, diag + (word[i - 1] != k[j - 1])});
        diag = up;
      }
    }
    if (prefix_unique && k.size() > word.size() && k.substr(0, word.size()) == word)
      row[k.size()] = 1;
    if (row[k.size()] < best_d) {
      best_d = row[k.size()];
      best = std::string(k);
    }
  }
  // A misspelling changes a few letters, not half the word.
  return best_d <= std::max<std::size_t>(2, word.size() / 3) ? best : std::string();
}

}  // namespace tcal
